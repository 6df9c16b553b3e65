! J2 plasticity with linear isotropic hardening (radial return, consistent tangent) as an
! Abaqus/Standard UMAT in Fortran 90: the fixture that proves voidlab's hidden-length CMNAME
! ABI with gfortran. The same model as crates/voidlab/fixtures/umat/j2_umat.c.
!
! PROPS = E, nu, sigma0, H; STATEV = p, then the plastic strain (NTENS, engineering shear).
! UMAT declares CHARACTER*80 CMNAME, as Abaqus documents, and requires the name J2_FORTRAN
! blank-padded to 80 characters; UMAT_LEN takes CMNAME as CHARACTER(LEN=*), whose length is
! the hidden argument, and requires it to be 80. A failed requirement returns a NaN stress.
subroutine umat(stress, statev, ddsdde, sse, spd, scd, rpl, ddsddt, drplde, drpldt, &
                stran, dstran, time, dtime, temp, dtemp, predef, dpred, cmname, ndi, nshr, &
                ntens, nstatv, props, nprops, coords, drot, pnewdt, celent, dfgrd0, dfgrd1, &
                noel, npt, layer, kspt, jstep, kinc)
  implicit none
  character(len=80), intent(in) :: cmname
  integer, intent(in) :: ndi, nshr, ntens, nstatv, nprops, noel, npt, layer, kspt, kinc
  integer, intent(in) :: jstep(4)
  double precision, intent(inout) :: stress(ntens), statev(nstatv), ddsdde(ntens, ntens)
  double precision, intent(inout) :: sse, spd, scd, rpl, ddsddt(ntens), drplde(ntens), drpldt
  double precision, intent(in) :: stran(ntens), dstran(ntens), time(2), dtime, temp, dtemp
  double precision, intent(in) :: predef(1), dpred(1), props(nprops), coords(3), drot(3, 3)
  double precision, intent(inout) :: pnewdt
  double precision, intent(in) :: celent, dfgrd0(3, 3), dfgrd1(3, 3)
  logical :: good
  good = cmname(1:10) == 'J2_FORTRAN' .and. len_trim(cmname) == 10
  call j2(stress, statev, ddsdde, sse, spd, stran, dstran, ntens, nstatv, props, nprops, good)
end subroutine umat

subroutine umat_len(stress, statev, ddsdde, sse, spd, scd, rpl, ddsddt, drplde, drpldt, &
                    stran, dstran, time, dtime, temp, dtemp, predef, dpred, cmname, ndi, nshr, &
                    ntens, nstatv, props, nprops, coords, drot, pnewdt, celent, dfgrd0, dfgrd1, &
                    noel, npt, layer, kspt, jstep, kinc)
  implicit none
  character(len=*), intent(in) :: cmname
  integer, intent(in) :: ndi, nshr, ntens, nstatv, nprops, noel, npt, layer, kspt, kinc
  integer, intent(in) :: jstep(4)
  double precision, intent(inout) :: stress(ntens), statev(nstatv), ddsdde(ntens, ntens)
  double precision, intent(inout) :: sse, spd, scd, rpl, ddsddt(ntens), drplde(ntens), drpldt
  double precision, intent(in) :: stran(ntens), dstran(ntens), time(2), dtime, temp, dtemp
  double precision, intent(in) :: predef(1), dpred(1), props(nprops), coords(3), drot(3, 3)
  double precision, intent(inout) :: pnewdt
  double precision, intent(in) :: celent, dfgrd0(3, 3), dfgrd1(3, 3)
  logical :: good
  good = len(cmname) == 80
  if (good) good = cmname(1:10) == 'J2_FORTRAN' .and. len_trim(cmname) == 10
  call j2(stress, statev, ddsdde, sse, spd, stran, dstran, ntens, nstatv, props, nprops, good)
end subroutine umat_len

subroutine j2(stress, statev, ddsdde, sse, spd, stran, dstran, ntens, nstatv, props, nprops, good)
  use, intrinsic :: ieee_arithmetic
  implicit none
  integer, intent(in) :: ntens, nstatv, nprops
  double precision, intent(inout) :: stress(ntens), statev(nstatv), ddsdde(ntens, ntens)
  double precision, intent(inout) :: sse, spd
  double precision, intent(in) :: stran(ntens), dstran(ntens), props(nprops)
  logical, intent(in) :: good
  double precision :: e, nu, sigma0, h, g, k, lame, tr, mean, ss, q, f, dp, theta, theta_bar
  double precision :: s(ntens), w(ntens), kron
  integer :: i, j
  if (.not. good .or. nprops < 4 .or. nstatv < 1 + ntens) then
    stress = ieee_value(1.0d0, ieee_quiet_nan)
    return
  end if
  e = props(1); nu = props(2); sigma0 = props(3); h = props(4)
  g = e / (2d0 * (1d0 + nu)); k = e / (3d0 * (1d0 - 2d0 * nu)); lame = k - 2d0 * g / 3d0
  ! w: 1 on direct components, 2 on shear ones (s:s and engineering shear)
  w = 2d0
  w(1:3) = 1d0
  tr = sum(dstran(1:3))
  do i = 1, ntens
    if (i <= 3) then
      stress(i) = stress(i) + lame * tr + 2d0 * g * dstran(i)
    else
      stress(i) = stress(i) + g * dstran(i)
    end if
  end do
  mean = sum(stress(1:3)) / 3d0
  s = stress
  s(1:3) = s(1:3) - mean
  ss = sum(w * s * s)
  q = sqrt(1.5d0 * ss)
  f = q - (sigma0 + h * statev(1))
  dp = 0d0
  theta = 1d0
  theta_bar = 0d0
  if (f > 0d0) then
    dp = f / (3d0 * g + h)
    stress = stress - 3d0 * g * dp / q * s
    statev(2:1 + ntens) = statev(2:1 + ntens) + w * 1.5d0 * dp * s / q
    statev(1) = statev(1) + dp
    spd = spd + (q - 3d0 * g * dp) * dp
    theta = 1d0 - 3d0 * g * dp / q
    theta_bar = 3d0 * g / (3d0 * g + h) - 3d0 * g * dp / q
  end if
  do j = 1, ntens
    do i = 1, ntens
      kron = 0d0
      if (i == j) kron = 1d0
      if (i <= 3 .and. j <= 3) then
        ddsdde(i, j) = k + 2d0 * g * theta * (kron - 1d0 / 3d0)
      else
        ddsdde(i, j) = g * theta * kron
      end if
      if (theta_bar /= 0d0) ddsdde(i, j) = ddsdde(i, j) - 2d0 * g * theta_bar * s(i) * s(j) / ss
    end do
  end do
  sse = 0.5d0 * sum(stress * (stran + dstran - statev(2:1 + ntens)))
end subroutine j2
