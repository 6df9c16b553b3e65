//! Grid shape functions in 1D: linear (classic MPM) and GIMP (generalized interpolation).
//!
//! GIMP (Bardenhagen & Kober 2004) convolves the linear hat with the particle's
//! characteristic function of half-length `l_p`; the weight and its gradient are then
//! continuous as a particle crosses a node, which removes the cell-crossing noise of
//! linear MPM (whose gradient jumps from `+1/h` to `−1/h` at a node).

/// Which shape function the grid uses (`[scene] shape_function`, default `"gimp"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ShapeFunction {
    /// Linear hat functions on the nodes:
    /// ```text
    /// S(r) = 1 − |r|/h  for |r| < h,  0 otherwise;   r = x_p − x_i
    /// ```
    Linear,
    /// Contiguous-particle GIMP with particle half-length `l_p ≤ h/2`:
    /// ```text
    /// S(r) = 1 − (r² + l_p²)/(2 h l_p)          |r| < l_p
    ///      = 1 − |r|/h                          l_p ≤ |r| < h − l_p
    ///      = (h + l_p − |r|)²/(4 h l_p)         h − l_p ≤ |r| < h + l_p
    ///      = 0                                  otherwise
    /// ```
    #[default]
    Gimp,
}

/// The nodes a particle touches, with weights `S_ip` and gradients `∂S_ip/∂x`.
///
/// At most four nodes: linear touches 2, GIMP with `l_p ≤ h/2` at most 3 (4 slots keep the
/// boundary case `l_p = h/2` exact).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Stencil {
    /// Index of the first node.
    pub first: usize,
    /// Number of nodes used.
    pub len: usize,
    /// Weights `S_ip`, summing to 1 (partition of unity).
    pub weight: [f64; 4],
    /// Gradients `∂S_ip/∂x`, summing to 0.
    pub gradient: [f64; 4],
}

impl ShapeFunction {
    /// Weight and gradient of one node at signed distance `r = x_p − x_i`, cell size `h`,
    /// particle half-length `half_length` (ignored by `Linear`).
    ///
    /// ```text
    /// GIMP gradient:  −r/(h l_p) | −sign(r)/h | −sign(r)(h + l_p − |r|)/(2 h l_p)   (regions as in S)
    /// ```
    pub fn weight_gradient(self, r: f64, h: f64, half_length: f64) -> (f64, f64) {
        let a = r.abs();
        let s = if r < 0.0 { -1.0 } else { 1.0 };
        match self {
            ShapeFunction::Linear => {
                if a < h {
                    (1.0 - a / h, -s / h)
                } else {
                    (0.0, 0.0)
                }
            }
            ShapeFunction::Gimp => {
                let lp = half_length;
                if a < lp {
                    (1.0 - (r * r + lp * lp) / (2.0 * h * lp), -r / (h * lp))
                } else if a < h - lp {
                    (1.0 - a / h, -s / h)
                } else if a < h + lp {
                    let d = h + lp - a;
                    (d * d / (4.0 * h * lp), -s * d / (2.0 * h * lp))
                } else {
                    (0.0, 0.0)
                }
            }
        }
    }

    /// Half-width of the support around a particle.
    ///
    /// ```text
    /// linear: h;   GIMP: h + l_p
    /// ```
    pub fn support(self, h: f64, half_length: f64) -> f64 {
        match self {
            ShapeFunction::Linear => h,
            ShapeFunction::Gimp => h + half_length,
        }
    }

    /// The stencil of a particle at `x` on a uniform grid with node `i` at `origin + i h`
    /// and `nodes` nodes; `None` if the support leaves the grid.
    pub fn stencil(
        self,
        x: f64,
        half_length: f64,
        origin: f64,
        h: f64,
        nodes: usize,
    ) -> Option<Stencil> {
        if self == ShapeFunction::Linear {
            // The cell holding x, so that a particle exactly on a node gets one-sided,
            // consistent gradients (−1/h, +1/h) instead of the hat's ambiguous kink.
            let j = ((x - origin) / h).floor();
            if !(j >= 0.0 && j + 1.0 < nodes as f64) {
                return None;
            }
            let xi = (x - origin) / h - j;
            return Some(Stencil {
                first: j as usize,
                len: 2,
                weight: [1.0 - xi, xi, 0.0, 0.0],
                gradient: [-1.0 / h, 1.0 / h, 0.0, 0.0],
            });
        }
        let reach = self.support(h, half_length);
        let lo = ((x - reach - origin) / h).floor();
        let hi = ((x + reach - origin) / h).ceil();
        if !(lo >= 0.0 && hi < nodes as f64) {
            return None;
        }
        let (lo, hi) = (lo as usize, hi as usize);
        let mut st = Stencil {
            first: lo,
            ..Stencil::default()
        };
        for i in lo..=hi {
            let (w, g) = self.weight_gradient(x - (origin + i as f64 * h), h, half_length);
            if w > 0.0 || g != 0.0 {
                if st.len == 0 {
                    st.first = i;
                }
                let k = i - st.first;
                if k >= 4 {
                    return None;
                }
                st.weight[k] = w;
                st.gradient[k] = g;
                st.len = k + 1;
            }
        }
        Some(st)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn partition_of_unity_works() {
        // Both shape functions must reproduce constants and linear fields exactly
        // (sum S = 1, sum S x_i = x_p, sum G = 0, sum G x_i = 1) anywhere inside the grid.
        let (h, origin, n) = (0.1, -1.0, 30);
        for shape in [ShapeFunction::Linear, ShapeFunction::Gimp] {
            for k in 0..200 {
                let x = -0.7 + 1.3 * k as f64 / 199.0;
                let st = shape.stencil(x, h / 6.0, origin, h, n).unwrap();
                let (mut s0, mut s1, mut g0, mut g1) = (0.0, 0.0, 0.0, 0.0);
                for j in 0..st.len {
                    let xi = origin + (st.first + j) as f64 * h;
                    s0 += st.weight[j];
                    s1 += st.weight[j] * xi;
                    g0 += st.gradient[j];
                    g1 += st.gradient[j] * xi;
                }
                assert_relative_eq!(s0, 1.0, epsilon = 1e-12);
                assert_relative_eq!(s1, x, epsilon = 1e-12);
                assert_relative_eq!(g0, 0.0, epsilon = 1e-9);
                assert_relative_eq!(g1, 1.0, epsilon = 1e-9);
            }
        }
    }

    #[test]
    fn gimp_gradient_works() {
        // The GIMP gradient is the derivative of its weight (central differences), and it
        // is continuous through a node, unlike the linear one.
        let (h, lp) = (1.0, 1.0 / 6.0);
        for k in 0..400 {
            let r = -1.3 + 2.6 * k as f64 / 399.0;
            let e = 1e-6;
            let fd = (ShapeFunction::Gimp.weight_gradient(r + e, h, lp).0
                - ShapeFunction::Gimp.weight_gradient(r - e, h, lp).0)
                / (2.0 * e);
            let g = ShapeFunction::Gimp.weight_gradient(r, h, lp).1;
            assert!((fd - g).abs() < 1e-6, "r = {r}: fd {fd} vs {g}");
        }
        let g_left = ShapeFunction::Gimp.weight_gradient(-1e-9, h, lp).1;
        let g_right = ShapeFunction::Gimp.weight_gradient(1e-9, h, lp).1;
        assert!((g_left - g_right).abs() < 1e-6);
        let l_left = ShapeFunction::Linear.weight_gradient(-1e-9, h, lp).1;
        let l_right = ShapeFunction::Linear.weight_gradient(1e-9, h, lp).1;
        assert_relative_eq!(l_left - l_right, 2.0);
    }

    #[test]
    fn stencil_handles_errors() {
        // Supports leaving the grid are refused, not truncated (that would break momentum).
        assert!(ShapeFunction::Gimp
            .stencil(0.01, 0.05, 0.0, 0.1, 10)
            .is_none());
        assert!(ShapeFunction::Gimp
            .stencil(0.89, 0.05, 0.0, 0.1, 10)
            .is_none());
        assert!(ShapeFunction::Gimp
            .stencil(0.5, 0.05, 0.0, 0.1, 10)
            .is_some());
        assert!(ShapeFunction::Linear
            .stencil(f64::NAN, 0.05, 0.0, 0.1, 10)
            .is_none());
    }
}
