//! CalculiX runs voidlab's GTN UMAT (`@ABAQUS_VOIDLAB_UMAT`, loaded from `libVOIDLAB.so`):
//! one element on a homogeneous strain path against the kernel, and a notched plate that
//! softens. Needs the ccx that `scripts/build-calculix` builds (`scripts/install-test-deps`);
//! `VOIDLAB_SKIP_CALCULIX=1` skips these tests, anything else without ccx fails them.

mod support;

use std::path::{Path, PathBuf};
use std::process::Command;

use support::*;

/// The ccx with external-behaviour support: `VOIDLAB_CCX`, else the build script's cache.
/// `None` only when `VOIDLAB_SKIP_CALCULIX=1`.
fn ccx() -> Option<PathBuf> {
    if std::env::var("VOIDLAB_SKIP_CALCULIX").as_deref() == Ok("1") {
        eprintln!("VOIDLAB_SKIP_CALCULIX=1: the CalculiX tests are skipped");
        return None;
    }
    let path = match std::env::var_os("VOIDLAB_CCX") {
        Some(p) => PathBuf::from(p),
        None => {
            let cache = std::env::var_os("VOIDLAB_CACHE")
                .map(PathBuf::from)
                .or_else(|| std::env::var_os("HOME").map(|h| Path::new(&h).join(".cache/voidlab")))
                .expect("neither VOIDLAB_CACHE nor HOME is set");
            cache.join("calculix/ccx")
        }
    };
    assert!(
        path.is_file(),
        "CalculiX with UMAT support not found at {}: run scripts/install-test-deps (or \
         scripts/build-calculix), or set VOIDLAB_SKIP_CALCULIX=1 to skip the CalculiX tests",
        path.display()
    );
    Some(path)
}

/// The shared library cargo built beside this test.
fn library() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let deps = exe.parent().unwrap();
    [
        deps.join("libvoidlab_umat.so"),
        deps.parent().unwrap().join("libvoidlab_umat.so"),
    ]
    .into_iter()
    .find(|p| p.exists())
    .expect("libvoidlab_umat.so not built")
}

/// A fresh output folder for one model, with `libVOIDLAB.so` linked to the UMAT library.
fn workdir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("calculix")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::os::unix::fs::symlink(library(), dir.join("libVOIDLAB.so")).unwrap();
    dir
}

/// Copies the deck `name.inp` from tests/calculix into `dir` and runs ccx there.
fn run_ccx(ccx: &Path, dir: &Path, name: &str) -> String {
    let deck = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/calculix")
        .join(format!("{name}.inp"));
    std::fs::copy(&deck, dir.join(format!("{name}.inp"))).unwrap();
    let out = Command::new(ccx)
        .arg("-i")
        .arg(name)
        .current_dir(dir)
        .env("LD_LIBRARY_PATH", dir)
        .env("OMP_NUM_THREADS", "1")
        .env("CCX_NPROC_STIFFNESS", "1")
        .output()
        .unwrap();
    let log = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    std::fs::write(dir.join(format!("{name}.log")), &log).unwrap();
    assert!(
        out.status.success() && !log.contains("*ERROR"),
        "ccx failed on {name} (log in {}):\n{}",
        dir.display(),
        &log[log.len().saturating_sub(3000)..]
    );
    std::fs::read_to_string(dir.join(format!("{name}.dat"))).unwrap()
}

/// One block of a .dat file: its time and its rows (leading integers dropped).
#[derive(Debug)]
struct DatBlock {
    time: f64,
    rows: Vec<(Vec<i64>, Vec<f64>)>,
}

/// The blocks of a .dat file whose header starts with `header`.
fn dat_blocks(dat: &str, header: &str, integers: usize) -> Vec<DatBlock> {
    let mut blocks = Vec::new();
    let mut lines = dat.lines().peekable();
    while let Some(line) = lines.next() {
        let l = line.trim();
        if !l.starts_with(header) {
            continue;
        }
        let time: f64 = l.rsplit(' ').next().unwrap().parse().unwrap();
        let mut rows = Vec::new();
        while let Some(next) = lines.peek() {
            let t = next.trim();
            if t.is_empty() {
                if rows.is_empty() {
                    lines.next();
                    continue;
                }
                break;
            }
            let fields: Vec<&str> = t.split_whitespace().collect();
            let ints = fields[..integers]
                .iter()
                .map(|f| f.parse().unwrap())
                .collect();
            let values = fields[integers..]
                .iter()
                .map(|f| f.parse().unwrap())
                .collect();
            rows.push((ints, values));
            lines.next();
        }
        blocks.push(DatBlock { time, rows });
    }
    blocks
}

/// (a) One C3D8 element, all nodes prescribed: ccx's stress and porosity history at the 8
/// integration points against the kernel on the same strain path, within 1e-6 relative
/// (ccx prints 7 significant digits).
#[test]
fn calculix_single_element_matches_kernel() {
    let Some(ccx) = ccx() else { return };
    let dir = workdir("single_element");
    let dat = run_ccx(&ccx, &dir, "single_element");
    // E in the order [11, 22, 33, 23, 13, 12], as the deck prescribes it
    let strain = [0.03, -0.005, 0.008, -0.006, 0.004, 0.01];
    let props = [
        210e9, 0.3, 300e6, 1e9, 1.5, 1.0, 2.25, 0.01, 0.0, 0.0, 0.04, 0.02, 0.01,
    ];
    let n = 50;
    let reference = kernel_path(&props, &straight(strain, n));
    let stresses = dat_blocks(&dat, "stresses (elem, integ.pnt.", 2);
    let strains = dat_blocks(&dat, "strains (elem, integ.pnt.", 2);
    let sdv = dat_blocks(&dat, "internal state variables (elem, integ.pnt.", 2);
    assert_eq!((stresses.len(), strains.len(), sdv.len()), (n, n, n));
    let mut worst: f64 = 0.0;
    for (k, r) in reference.iter().enumerate() {
        let t = (k + 1) as f64 / n as f64;
        assert!(
            (stresses[k].time - t).abs() < 1e-9,
            "increment {k} at t = {}",
            stresses[k].time
        );
        assert_eq!(stresses[k].rows.len(), 8, "eight integration points");
        let scale = r.stress.iter().fold(0.0f64, |m, s| m.max(s.abs()));
        for ((s, e), v) in stresses[k]
            .rows
            .iter()
            .zip(&strains[k].rows)
            .zip(&sdv[k].rows)
        {
            // ccx order: xx, yy, zz, xy, xz, yz (tensor shears)
            let (s, e, v) = (&s.1, &e.1, &v.1);
            let expected_strain = [
                strain[0], strain[1], strain[2], strain[5], strain[4], strain[3],
            ];
            for c in 0..6 {
                assert!(
                    (e[c] - t * expected_strain[c]).abs() <= 1e-6 * 0.03,
                    "strain path"
                );
            }
            let ccx_stress = [s[0], s[1], s[2], s[5], s[4], s[3]];
            for (c, (a, b)) in ccx_stress.iter().zip(&r.stress).enumerate() {
                let err = (a - b).abs() / scale;
                worst = worst.max(err);
                assert!(err <= 1e-6, "increment {k}, component {c}: {a} vs {b}");
            }
            let ef = (v[0] - r.porosity).abs() / r.porosity;
            assert!(
                ef <= 1e-6,
                "increment {k}: porosity {} vs {}",
                v[0],
                r.porosity
            );
            assert_eq!(v[8], 1.0, "status");
        }
    }
    let last = reference.last().unwrap();
    assert!(
        last.porosity > 0.011,
        "the voids grow: f = {}",
        last.porosity
    );
    assert!(last.matrix_plastic_strain > 0.01);
    eprintln!("single element: worst stress error {worst:.2e} (relative to max |σ|)");
}

/// The notched plate's mesh: a quarter (x ≥ 0, y ≥ 0) of a plate of half-length `L`,
/// half-height `H`, with a semicircular notch of radius `R` centred at (0, H), one element
/// thick. Returns the deck text and the centroid (x, y) of each element.
fn notched_mesh(nx: usize, ny: usize) -> (String, Vec<(f64, f64)>) {
    let (l, h, r, t) = (10e-3, 5e-3, 2.5e-3, 1e-3);
    let xs: Vec<f64> = (0..=nx)
        .map(|i| l * (i as f64 / nx as f64).powf(1.6))
        .collect();
    let top = |x: f64| if x < r { h - (r * r - x * x).sqrt() } else { h };
    let id = |i: usize, j: usize, k: usize| 1 + i + (nx + 1) * (j + (ny + 1) * k);
    let mut deck = String::from("*NODE, NSET=NALL\n");
    let mut coords = std::collections::HashMap::new();
    for k in 0..2 {
        for j in 0..=ny {
            for (i, &x) in xs.iter().enumerate() {
                let y = top(x) * j as f64 / ny as f64;
                coords.insert(id(i, j, k), (x, y));
                deck += &format!(
                    "{}, {:.9e}, {:.9e}, {:.9e}\n",
                    id(i, j, k),
                    x,
                    y,
                    k as f64 * t
                );
            }
        }
    }
    deck += "*ELEMENT, TYPE=C3D8, ELSET=EALL\n";
    let mut centroids = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            let face = [
                id(i, j, 0),
                id(i + 1, j, 0),
                id(i + 1, j + 1, 0),
                id(i, j + 1, 0),
            ];
            let e = 1 + i + nx * j;
            let nodes: Vec<String> = face
                .iter()
                .chain(face.map(|n| n + (nx + 1) * (ny + 1)).iter())
                .map(|n| n.to_string())
                .collect();
            deck += &format!("{e}, {}\n", nodes.join(", "));
            let c = face.iter().fold((0.0, 0.0), |a, n| {
                (a.0 + coords[n].0 / 4.0, a.1 + coords[n].1 / 4.0)
            });
            centroids.push(c);
        }
    }
    let set = |name: &str, nodes: Vec<usize>| {
        let mut s = format!("*NSET, NSET={name}\n");
        for chunk in nodes.chunks(8) {
            s += &chunk
                .iter()
                .map(|n| n.to_string())
                .collect::<Vec<_>>()
                .join(", ");
            s += "\n";
        }
        s
    };
    let all = |f: &dyn Fn(usize, usize) -> bool| {
        (0..2)
            .flat_map(|k| (0..=ny).flat_map(move |j| (0..=nx).map(move |i| (i, j, k))))
            .filter(|&(i, j, _)| f(i, j))
            .map(|(i, j, k)| id(i, j, k))
            .collect::<Vec<_>>()
    };
    deck += &set("XSYM", all(&|i, _| i == 0));
    deck += &set("YSYM", all(&|_, j| j == 0));
    deck += &set("LOAD", all(&|i, _| i == nx));
    (deck, centroids)
}

/// (b) The notched plate localizes: the load passes a maximum and softens, and the voids
/// grow most in the notch section. The load–displacement curve goes to
/// `load_displacement.csv` in the test's output folder.
#[test]
fn calculix_notched_plate_softens() {
    let Some(ccx) = ccx() else { return };
    let dir = workdir("notched_plate");
    let (nx, ny) = (16, 8);
    let (mesh, centroids) = notched_mesh(nx, ny);
    std::fs::write(dir.join("mesh.inp"), mesh).unwrap();
    let dat = run_ccx(&ccx, &dir, "notched_plate");
    let u_end = 0.2e-3;
    let forces = dat_blocks(&dat, "total force (fx,fy,fz)", 0);
    let curve: Vec<(f64, f64)> = forces
        .iter()
        .map(|b| (b.time * u_end, b.rows[0].1[0]))
        .collect();
    let mut csv = String::from("displacement,force\n0,0\n");
    for (u, f) in &curve {
        csv += &format!("{u:e},{f:e}\n");
    }
    std::fs::write(dir.join("load_displacement.csv"), csv).unwrap();
    assert!(curve.len() >= 20, "{} increments", curve.len());
    let (i_max, &(u_max, f_max)) = curve
        .iter()
        .enumerate()
        .max_by(|a, b| a.1 .1.total_cmp(&b.1 .1))
        .unwrap();
    let (u_last, f_last) = *curve.last().unwrap();
    eprintln!(
        "notched plate: {} increments, peak load {f_max:.4e} N at u = {u_max:.3e} m, \
         final {f_last:.4e} N at {u_last:.3e} m (curve in {})",
        curve.len(),
        dir.join("load_displacement.csv").display()
    );
    assert!(
        i_max > 0 && i_max + 1 < curve.len(),
        "the maximum is inside the curve"
    );
    assert!(f_last < 0.9 * f_max, "the load softens after its maximum");
    assert!(
        (u_last - u_end).abs() < 1e-9,
        "the run reached the end displacement"
    );
    // voids: the largest porosity at the end is in the notch section
    let sdv = dat_blocks(&dat, "internal state variables (elem, integ.pnt.", 2);
    let last = sdv.last().unwrap();
    let (elem, f_peak) = last
        .rows
        .iter()
        .map(|(ids, v)| (ids[0] as usize, v[0]))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap();
    let (x, y) = centroids[elem - 1];
    eprintln!(
        "notched plate: largest porosity {f_peak:.4} in element {elem} at x = {x:.3e}, y = {y:.3e}"
    );
    assert!(f_peak > 0.04, "the voids grow: f = {f_peak}");
    assert!(
        elem <= nx * ny && (elem - 1) % nx == 0,
        "in the first element column (x = 0), element {elem}"
    );
    let f_far: f64 = last
        .rows
        .iter()
        .filter(|(ids, _)| (ids[0] as usize - 1) % nx == nx - 1)
        .map(|(_, v)| v[0])
        .fold(0.0, f64::max);
    assert!(
        f_far < 0.5 * f_peak,
        "far from the notch the voids barely grow: {f_far}"
    );
}
