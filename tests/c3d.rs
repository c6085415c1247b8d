#![cfg(not(target_arch = "wasm32"))] // native: runs the CLI or reads files; the wasm tests are tests/web*.rs
//! C3D: the reader against files made by the documented writer (`kneeload::io::c3d::write`,
//! which `kneeload to-c3d` uses): the plates' mechanics on tilted and turned plates with either
//! sign of ORIGIN, the demo child and OpenSim's subject01 giving through C3D the loads they give
//! through their text exports, a session of C3D walks in `kneeload batch`, and a catalogue of
//! broken files with the message each must get.

mod common;

use common::{fixture, shared};
use kneeload::geom::Vec3;
use kneeload::io::c3d::{C3dRecord, EXAMPLE_CALIBRATION, PlateOutput, PlateRecord, write};
use kneeload::io::{FileFormat, ParseOptions, PlateBaseline};
use std::path::{Path, PathBuf};
use std::process::Command;

fn kneeload(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_kneeload")).args(args).output().unwrap()
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("kneeload-c3d-{name}-{}", std::process::id()));
    std::fs::remove_dir_all(&d).ok();
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run_ok(args: &[&str]) -> String {
    let o = kneeload(args);
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(o.status.success(), "kneeload {args:?}\n{out}\n{}", String::from_utf8_lossy(&o.stderr));
    out
}

/// `kneeload to-c3d` of the fixture description `description` into `out`.
fn to_c3d(description: &str, out: &Path) {
    run_ok(&["to-c3d", fixture(description).to_str().unwrap(), "--out", out.to_str().unwrap()]);
}

/// frames.csv as rows of numbers, by column name.
fn frames(dir: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(dir.join("frames.csv")).unwrap();
    let mut lines = text.lines();
    let head: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines.map(|l| l.split(',').map(|c| c.parse().unwrap_or(f64::NAN)).collect()).collect();
    (head, rows)
}

/// The largest difference of the knee, hip and ankle contact-force columns (×BW) between two
/// runs' frames.csv, over frames `range` (all when None).
fn largest_load_difference(a: &Path, b: &Path, skip_last: usize) -> (f64, String) {
    let ((ha, ra), (hb, rb)) = (frames(a), frames(b));
    assert_eq!(ha, hb);
    assert_eq!(ra.len(), rb.len());
    let mut worst = (0.0, String::new());
    for (c, name) in
        ha.iter().enumerate().filter(|(_, n)| n.ends_with("_bw") && (n.contains("knee") || n.contains("hip") || n.contains("ankle")))
    {
        for f in 0..ra.len() - skip_last {
            let d = (ra[f][c] - rb[f][c]).abs();
            if d > worst.0 {
                worst = (d, format!("{name} at frame {}", f + 1));
            }
        }
    }
    worst
}

/// A plate 600 x 400 mm with its axes turned by `yaw` about the vertical and tilted by `tilt`
/// (rad), centred at `centre` (lab Z up), plate z pointing into the floor.
fn plate_corners(centre: Vec3, yaw: f64, tilt: f64) -> [Vec3; 4] {
    let r = nalgebra::Rotation3::from_axis_angle(&Vec3::z_axis(), yaw).into_inner()
        * nalgebra::Rotation3::from_axis_angle(&Vec3::x_axis(), tilt).into_inner();
    // Plate x along lab X, plate y along lab -Y: z = x × y points down.
    let (x, y) = (r * Vec3::new(0.3, 0.0, 0.0), r * Vec3::new(0.0, -0.2, 0.0));
    [centre + x + y, centre - x + y, centre - x - y, centre + x - y]
}

#[test]
fn a_written_plate_reads_back_its_ground_reaction_centre_of_pressure_and_free_moment() {
    for output in [
        PlateOutput::SixComponent,
        PlateOutput::Kistler { a_m: 0.12, b_m: 0.2 },
        PlateOutput::Calibrated { cal: Box::new(EXAMPLE_CALIBRATION) },
    ] {
        written_plates_read_back(output);
    }
}

fn written_plates_read_back(output: PlateOutput) {
    println!("plates stored as {output:?}");
    let dir = temp("plates");
    let n = 50;
    let rate = 100.0;
    let k = 4;
    // A foot's wrench moving across each plate: GRF on the subject (up +Z), CoP on the surface.
    let plates: Vec<PlateRecord> = [(Vec3::new(0.3, 0.2, 0.0), 0.0, 0.0), (Vec3::new(0.9, 0.25, 0.01), 0.4, 0.03)]
        .iter()
        .map(|(c, yaw, tilt)| {
            let corners = plate_corners(*c, *yaw, *tilt);
            let normal = (corners[0] - corners[1]).cross(&(corners[1] - corners[2])).normalize();
            let up = if normal.z > 0.0 { normal } else { -normal };
            let (mut force, mut cop, mut free) = (Vec::new(), Vec::new(), Vec::new());
            for s in 0..n * k {
                let t = s as f64 / (n * k) as f64;
                let along = (corners[0] - corners[1]).normalize();
                force.push(up * (650.0 * (std::f64::consts::PI * t).sin() + 30.0) + along * (60.0 * (t - 0.5)));
                cop.push(c + along * (0.2 * (t - 0.5)));
                free.push(up * (3.0 * (t - 0.3)));
            }
            PlateRecord { corners, depth_m: 0.043, force, cop, free_moment: free, output: output.clone() }
        })
        .collect();
    let markers = vec![("M1".to_string(), (0..n).map(|f| Vec3::new(0.1 * f as f64, 0.5, 1.0)).collect::<Vec<_>>())];
    let record = C3dRecord {
        point_rate_hz: rate,
        markers,
        analog_per_frame: k,
        plates: plates.clone(),
        channels: vec![("EMG1".into(), "V".into(), (0..n * k).map(|s| (s as f64 * 0.1).sin() * 1e-3).collect())],
        events: vec![],
    };
    let path = dir.join("plates.c3d");
    write(&path, &record).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(FileFormat::detect_bytes(&bytes), Some(FileFormat::C3d));
    let sf = FileFormat::C3dAnalog.parse_bytes(&bytes, "plates.c3d").unwrap();
    assert_eq!(sf.rate_hz, Some(rate * k as f64));
    assert_eq!(sf.frames, n * k);
    for (i, p) in plates.iter().enumerate() {
        let name = format!("FP{}", i + 1);
        let f = sf.vector3(&format!("FORCE:{name}")).unwrap();
        let c = sf.vector3(&format!("COFP:{name}")).unwrap();
        let t = sf.vector3(&format!("FREEMOMENT:{name}")).unwrap();
        for s in 0..n * k {
            // Single precision in the file: forces to 1e-3 N, points to 10 µm.
            assert!(
                (f[s] - p.force[s]).norm() < 2e-3 * p.force[s].norm().max(1.0),
                "{name} sample {s}: force {:?} vs {:?}",
                f[s],
                p.force[s]
            );
            assert!((c[s] - p.cop[s]).norm() < 1e-5, "{name} sample {s}: CoP {:?} vs {:?}", c[s], p.cop[s]);
            assert!((t[s] - p.free_moment[s]).norm() < 2e-3, "{name} sample {s}: free moment {:?} vs {:?}", t[s], p.free_moment[s]);
        }
    }
    let emg = sf.find("EMG1").unwrap();
    assert!((emg.data[0][7] - (0.7f64).sin() * 1e-3).abs() < 1e-9);
    let m = FileFormat::C3d.parse_bytes(&bytes, "plates.c3d").unwrap();
    assert_eq!((m.frames, m.rate_hz, m.length_unit.as_deref()), (n, Some(rate), Some("mm")));
    assert!((m.vector3("M1").unwrap()[7] - Vec3::new(700.0, 500.0, 1000.0)).norm() < 1e-3);
}

/// A C3D of one plate's raw channels, made with c3dio directly (not [`write`]): 10 frames at
/// 100 Hz, POINT:UNITS mm, the channels (label, unit, one value held for every sample) as
/// analog channels 1.., the plate of `plate_type` on those channels with `corners` (mm),
/// `origin` (mm) and, when given, `cal_columns`: CAL_MATRIX's 36 values in the order they are
/// stored, a column at a time (c3d.org), so that the reader's reading order is what is tested.
fn raw_plate_c3d(
    path: &Path,
    plate_type: c3dio::ForcePlatformType,
    channels: &[(&str, &str, f64)],
    corners: [[f32; 3]; 4],
    origin: [f32; 3],
    cal_columns: Option<[f32; 36]>,
) {
    raw_plate_c3d_with(path, plate_type, channels, corners, origin, cal_columns, [0, 0], &|_, c| channels[c].2);
}

/// [`raw_plate_c3d`] with FORCE_PLATFORM:ZERO `zero` and channel `c`'s value at frame `f`
/// (0-based) from `value`.
#[allow(clippy::too_many_arguments)]
fn raw_plate_c3d_with(
    path: &Path,
    plate_type: c3dio::ForcePlatformType,
    channels: &[(&str, &str, f64)],
    corners: [[f32; 3]; 4],
    origin: [f32; 3],
    cal_columns: Option<[f32; 36]>,
    zero: [u16; 2],
    value: &dyn Fn(usize, usize) -> f64,
) {
    let frames = 10;
    let mut c3d = c3dio::C3dBuilder::new().build();
    for g in ["POINT", "ANALOG", "FORCE_PLATFORM", "EVENT", "EVENT_CONTEXT", "MANUFACTURER", "SEG"] {
        c3d.parameters.insert_group(g, String::new());
    }
    let p = &mut c3d.points;
    p.labels = vec!["M1".into()];
    p.descriptions = vec![String::new()];
    p.units = ['m', 'm', ' ', ' '];
    p.frame_rate = 100.0;
    p.scale_factor = 1.0;
    p.first_frame = 1;
    p.last_frame = frames as u16;
    p.format = c3dio::DataFormat::Float;
    let mut grid = grid::Grid::new(frames, 1);
    for f in 0..frames {
        grid[f][0] = c3dio::MarkerPoint { point: [100.0, 200.0, 900.0], residual: 0.5, cameras: [true; 7] };
    }
    p.points = grid;
    let a = &mut c3d.analog;
    a.labels = channels.iter().map(|c| c.0.to_string()).collect();
    a.descriptions = vec![String::new(); channels.len()];
    a.units = channels.iter().map(|c| c.1.to_string()).collect();
    a.scales = vec![1.0; channels.len()];
    a.offset = c3dio::AnalogOffset::Signed(vec![0; channels.len()]);
    a.gen_scale = 1.0;
    a.rate = 100.0;
    a.samples_per_channel_per_frame = 1;
    a.samples_per_frame = channels.len() as u16;
    a.bits = 16;
    let mut grid = grid::Grid::new(frames, channels.len());
    for s in 0..frames {
        for c in 0..channels.len() {
            grid[s][c] = value(s, c);
        }
    }
    a.analog = grid;
    let mut fp = c3dio::ForcePlatform { plate_type, ..Default::default() };
    for (i, c) in corners.iter().enumerate() {
        fp.corners[i] = *c;
    }
    *fp.origin = origin;
    for i in 0..channels.len().min(8) {
        fp.channels[i] = (i + 1) as u8;
    }
    // c3dio writes matrix[i][j] as value 6 i + j.
    fp.cal_matrix = cal_columns.map(|v| std::array::from_fn(|i| std::array::from_fn(|j| v[6 * i + j])));
    c3d.forces.force_platforms = vec![fp];
    c3d.forces.zero = zero;
    c3d.write_path(path.to_path_buf()).unwrap();
    let mut bytes = std::fs::read(path).unwrap();
    bytes.resize(bytes.len().div_ceil(512) * 512, 0);
    std::fs::write(path, bytes).unwrap();
}

/// A level 600 x 400 mm plate centred at lab (400, 300, 0) mm, plate x along lab X and plate y
/// along lab -Y, so plate z points down into the floor: corners in the C3D order.
const LEVEL_CORNERS: [[f32; 3]; 4] = [[700.0, 100.0, 0.0], [100.0, 100.0, 0.0], [100.0, 500.0, 0.0], [700.0, 500.0, 0.0]];

/// The plate frame of [`LEVEL_CORNERS`] to the lab (m): x' = x, y' = -y, z' = -z about its centre.
fn level_plate_to_lab(p: Vec3) -> Vec3 {
    Vec3::new(0.4 + p.x, 0.3 - p.y, -p.z)
}

#[test]
fn a_kistler_plate_s_eight_sensor_channels_give_the_load_a_foot_puts_on_its_surface() {
    // A foot pushes on the surface at plate (x0, y0) with the force f (plate axes, z down into
    // the plate: the load on the plate). Four sensors at (±a, ±b) lie |az0| below the surface.
    // Statics of the rigid top plate give what the sensor pairs read: the vertical load shared
    // bilinearly, the horizontal load's tipping moment about the sensors' plane as a couple on
    // the vertical sensors, its twist about z (the load lies off the x axis) between the two
    // x-sensor pairs.
    let dir = temp("kistler");
    let (a, b, az0) = (0.120, 0.200, -0.045);
    let (x0, y0) = (0.05, -0.08);
    let (fx, fz) = (60.0, 800.0);
    let share = |sx: f64, sy: f64| fz / 4.0 * (1.0 + sx * x0 / a) * (1.0 + sy * y0 / b);
    // Tipping: about the sensors' centre the horizontal load at height -az0 gives My = az0 fx
    // (plate axes, z down): a (-fz1 + fz2 + fz3 - fz4) = az0 fx.
    let c = az0 * fx / (4.0 * a);
    let (fz1, fz2, fz3, fz4) = (share(1.0, 1.0) - c, share(-1.0, 1.0) + c, share(-1.0, -1.0) + c, share(1.0, -1.0) - c);
    // Twist: Mz = -y0 fx = b (fx34 - fx12).
    let (fx12, fx34) = (fx / 2.0 + y0 * fx / (2.0 * b), fx / 2.0 - y0 * fx / (2.0 * b));
    let channels = [
        ("Fx12", "N", fx12),
        ("Fx34", "N", fx34),
        ("Fy14", "N", 0.0),
        ("Fy23", "N", 0.0),
        ("Fz1", "N", fz1),
        ("Fz2", "N", fz2),
        ("Fz3", "N", fz3),
        ("Fz4", "N", fz4),
    ];
    let path = dir.join("kistler.c3d");
    raw_plate_c3d(
        &path,
        c3dio::ForcePlatformType::Type3,
        &channels,
        LEVEL_CORNERS,
        [(a * 1e3) as f32, (b * 1e3) as f32, (az0 * 1e3) as f32],
        None,
    );
    let sf = FileFormat::C3dAnalog.parse_bytes(&std::fs::read(&path).unwrap(), "kistler.c3d").unwrap();
    let (grf, cop, free) =
        (sf.vector3("FORCE:FP1").unwrap()[3], sf.vector3("COFP:FP1").unwrap()[3], sf.vector3("FREEMOMENT:FP1").unwrap()[3]);
    let expect_grf = -(level_plate_to_lab(Vec3::new(fx, 0.0, fz)) - level_plate_to_lab(Vec3::zeros()));
    assert!((grf - expect_grf).norm() < 1e-3, "ground reaction {grf:?}, expected {expect_grf:?}");
    assert!((cop - level_plate_to_lab(Vec3::new(x0, y0, 0.0))).norm() < 1e-6, "centre of pressure {cop:?}");
    assert!(free.norm() < 1e-4, "free moment {free:?}");
    // A Kistler plate with no sensor spacing in ORIGIN is refused, naming it.
    raw_plate_c3d(&path, c3dio::ForcePlatformType::Type3, &channels, LEVEL_CORNERS, [0.0, 0.0, -45.0], None);
    let e = FileFormat::C3dAnalog.parse_bytes(&std::fs::read(&path).unwrap(), "kistler.c3d").unwrap_err().to_string();
    assert!(
        e.contains("kistler.c3d") && e.contains("FORCE_PLATFORM:ORIGIN of plate 1 (TYPE 3)") && e.contains("half the sensors' spacing"),
        "{e}"
    );
}

#[test]
fn a_type_4_plate_s_raw_channels_go_through_its_calibration_matrix_read_a_column_at_a_time() {
    // The transducer origin 40 mm below the surface centre; a foot's load at plate (x0, y0) on
    // the surface: moments about the origin M = (P - O) × f, in N·mm (POINT:UNITS mm). The six
    // raw channels are C⁻¹ [f; M] for a calibration matrix C with cross-talk.
    let dir = temp("type4");
    let f = Vec3::new(-40.0, 25.0, 700.0);
    let (x0, y0) = (-0.07, 0.11);
    let m = (Vec3::new(x0, y0, 0.0) - Vec3::new(0.0, 0.0, 0.040)).cross(&f) * 1e3;
    let cal = nalgebra::Matrix6::from_fn(|r, c| EXAMPLE_CALIBRATION[r][c]);
    let raw = cal.try_inverse().unwrap() * nalgebra::Vector6::new(f.x, f.y, f.z, m.x, m.y, m.z);
    let names = ["Fx", "Fy", "Fz", "Mx", "My", "Mz"];
    let channels: Vec<(&str, &str, f64)> = (0..6).map(|i| (names[i], "V", raw[i])).collect();
    let columns: [f32; 36] = std::array::from_fn(|k| EXAMPLE_CALIBRATION[k % 6][k / 6] as f32);
    let path = dir.join("type4.c3d");
    raw_plate_c3d(&path, c3dio::ForcePlatformType::Type4, &channels, LEVEL_CORNERS, [0.0, 0.0, -40.0], Some(columns));
    let read = |p: &Path| FileFormat::C3dAnalog.parse_bytes(&std::fs::read(p).unwrap(), "type4.c3d");
    let sf = read(&path).unwrap();
    let (grf, cop, free) =
        (sf.vector3("FORCE:FP1").unwrap()[3], sf.vector3("COFP:FP1").unwrap()[3], sf.vector3("FREEMOMENT:FP1").unwrap()[3]);
    let expect_grf = -(level_plate_to_lab(f) - level_plate_to_lab(Vec3::zeros()));
    // The raw channels are single-precision floats in the file: about 1e-7 relative.
    assert!((grf - expect_grf).norm() < 0.05, "ground reaction {grf:?}, expected {expect_grf:?}");
    assert!((cop - level_plate_to_lab(Vec3::new(x0, y0, 0.0))).norm() < 1e-4, "centre of pressure {cop:?}");
    assert!(free.norm() < 0.01, "free moment {free:?}");
    // The matrix read a row at a time (transposed) would put the load elsewhere.
    let rows: [f32; 36] = std::array::from_fn(|k| EXAMPLE_CALIBRATION[k / 6][k % 6] as f32);
    raw_plate_c3d(&path, c3dio::ForcePlatformType::Type4, &channels, LEVEL_CORNERS, [0.0, 0.0, -40.0], Some(rows));
    let wrong = read(&path).unwrap().vector3("COFP:FP1").unwrap()[3];
    assert!((wrong - cop).norm() > 0.01, "{wrong:?} vs {cop:?}");
    // A type 4 plate without its matrix is refused, naming the plate and the parameter.
    raw_plate_c3d(&path, c3dio::ForcePlatformType::Type4, &channels, LEVEL_CORNERS, [0.0, 0.0, -40.0], None);
    let e = read(&path).unwrap_err().to_string();
    assert!(e.contains("type4.c3d") && e.contains("force plate 1 is FORCE_PLATFORM:TYPE 4") && e.contains("CAL_MATRIX"), "{e}");
    // A type 1 plate (centre of pressure channels) is refused with the types that are read.
    raw_plate_c3d(&path, c3dio::ForcePlatformType::Type1, &channels, LEVEL_CORNERS, [0.0, 0.0, -40.0], None);
    let e = read(&path).unwrap_err().to_string();
    assert!(e.contains("force plate 1 is FORCE_PLATFORM:TYPE 1") && e.contains("types 2") && e.contains("3 (Kistler"), "{e}");
}

#[test]
fn the_transducer_lies_below_the_surface_whichever_sign_a_vendor_gives_origin_z() {
    // c3d.org's ORIGIN runs from the transducer to the surface centre (z < 0 on a plate whose
    // z points down); some vendors write +z. Both must give the same centre of pressure.
    let dir = temp("origin");
    let corners = plate_corners(Vec3::new(0.4, 0.3, 0.0), 0.2, 0.0);
    let s = 20;
    let force: Vec<Vec3> = (0..s).map(|i| Vec3::new(40.0, -25.0, 500.0 + i as f64)).collect();
    let cop: Vec<Vec3> = (0..s).map(|i| Vec3::new(0.35 + 0.005 * i as f64, 0.28, 0.0)).collect();
    let plate = PlateRecord {
        corners,
        depth_m: 0.05,
        force,
        cop: cop.clone(),
        free_moment: vec![Vec3::zeros(); s],
        output: PlateOutput::SixComponent,
    };
    let path = dir.join("o.c3d");
    let markers = vec![("M1".to_string(), vec![Vec3::new(0.1, 0.2, 0.9); s])];
    write(&path, &C3dRecord { point_rate_hz: 50.0, markers, analog_per_frame: 1, plates: vec![plate], channels: vec![], events: vec![] })
        .unwrap();
    let mut bytes = std::fs::read(&path).unwrap();
    let read = |b: &[u8]| FileFormat::C3dAnalog.parse_bytes(b, "o.c3d").unwrap().vector3("COFP:FP1").unwrap();
    let a = read(&bytes);
    // Flip the sign of ORIGIN's z in place: the float near -50 (mm) the writer put there.
    let at = bytes
        .windows(4)
        .position(|w| (f32::from_le_bytes([w[0], w[1], w[2], w[3]]) + 50.0).abs() < 1e-3)
        .expect("ORIGIN z in the parameter section");
    let z = f32::from_le_bytes([bytes[at], bytes[at + 1], bytes[at + 2], bytes[at + 3]]);
    bytes[at..at + 4].copy_from_slice(&(-z).to_le_bytes());
    let b = read(&bytes);
    for i in 0..s {
        assert!((a[i] - cop[i]).norm() < 1e-5 && (b[i] - cop[i]).norm() < 1e-5, "sample {i}: {:?} / {:?} vs {:?}", a[i], b[i], cop[i]);
    }
}

#[test]
fn the_demo_child_through_c3d_gives_the_loads_of_its_text_exports() {
    let dir = temp("demo");
    let c3d = dir.join("c3d");
    to_c3d("demo-child/kneeload-plates.json", &c3d);
    let desc = std::fs::read_to_string(c3d.join("kneeload.json")).unwrap();
    assert!(desc.contains("\"format\": \"c3d-analog\"") && desc.contains("\"format\": \"c3d\""), "{desc}");
    let (a, b) = (dir.join("text-run"), dir.join("c3d-run"));
    run_ok(&["run", fixture("demo-child/kneeload-plates.json").to_str().unwrap(), "--out", a.to_str().unwrap()]);
    let out = run_ok(&["run", c3d.to_str().unwrap(), "--out", b.to_str().unwrap()]);
    assert!(out.contains("exact 2301"), "{out}");
    // Single precision in the file; the last 0.1 s differ a little more because a C3D frame
    // carries its analog samples to the next frame (9 more plate samples after the last frame,
    // held at the last value), which moves the end of the 10 Hz GRF filter.
    let (d, at) = largest_load_difference(&a, &b, 10);
    println!("demo: largest contact-force difference text vs C3D {d:.2e} xBW ({at})");
    assert!(d < 1e-4, "{d} at {at}");
    let (d, at) = largest_load_difference(&a, &b, 0);
    assert!(d < 0.02, "{d} at {at}");
    // The EMG channels came through the C3D's analog section.
    let trial = common::trial(&c3d);
    let original = common::trial(&fixture("demo-child/kneeload-plates.json"));
    let (e, o) = (trial.emg.unwrap(), original.emg.unwrap());
    assert_eq!(e.channels.len(), o.channels.len());
    for (x, y) in e.channels.iter().zip(&o.channels) {
        assert_eq!(x.label, y.label);
        let worst = x.samples.iter().zip(&y.samples).map(|(p, q)| (p - q).abs()).fold(0.0, f64::max);
        assert!(worst < 1e-6 * y.samples.iter().fold(0.0f64, |m, v| m.max(v.abs())), "{}: {worst}", x.label);
    }
}

#[test]
fn the_demo_child_s_plates_stored_as_type_3_or_type_4_give_the_loads_of_type_2() {
    // The same plates as Kistler sensor channels, or as raw channels through a calibration
    // matrix with cross-talk: the same ground reactions, so the same loads (single precision).
    let dir = temp("types");
    let mut runs = Vec::new();
    for t in ["2", "3", "4"] {
        let c3d = dir.join(format!("type{t}"));
        run_ok(&[
            "to-c3d",
            fixture("demo-child/kneeload-plates.json").to_str().unwrap(),
            "--out",
            c3d.to_str().unwrap(),
            "--plate-type",
            t,
        ]);
        let out = dir.join(format!("run{t}"));
        let printed = run_ok(&["run", c3d.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        assert!(printed.contains("exact 2301"), "type {t}: {printed}");
        runs.push(out);
    }
    for (t, run) in ["3", "4"].iter().zip(&runs[1..]) {
        let (d, at) = largest_load_difference(&runs[0], run, 0);
        println!("demo: largest contact-force difference type 2 vs type {t} {d:.2e} xBW ({at})");
        assert!(d < 1e-4, "type {t}: {d} at {at}");
    }
    let bad = kneeload(&[
        "to-c3d",
        fixture("demo-child/kneeload-plates.json").to_str().unwrap(),
        "--out",
        dir.join("t5").to_str().unwrap(),
        "--plate-type",
        "5",
    ]);
    assert!(!bad.status.success() && String::from_utf8_lossy(&bad.stderr).contains("2..=4"), "{}", String::from_utf8_lossy(&bad.stderr));
}

#[test]
fn a_c3d_lists_no_plates_and_every_plate_is_used_with_its_foot_found() {
    let dir = temp("auto");
    let c3d = dir.join("c3d");
    to_c3d("demo-child/kneeload-plates.json", &c3d);
    let mut d: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(c3d.join("kneeload.json")).unwrap()).unwrap();
    d["force_plates"].as_object_mut().unwrap().remove("plates");
    d["force_plates"]["format"] = "c3d".into();
    std::fs::write(c3d.join("auto.json"), d.to_string()).unwrap();
    let (a, b) = (dir.join("listed"), dir.join("auto"));
    run_ok(&["run", c3d.join("kneeload.json").to_str().unwrap(), "--out", a.to_str().unwrap()]);
    run_ok(&["run", c3d.join("auto.json").to_str().unwrap(), "--out", b.to_str().unwrap()]);
    assert_eq!(largest_load_difference(&a, &b, 0).0, 0.0);
    // A text plate file still needs its plates listed.
    let text = d.to_string().replace("\"motion.c3d\"", "\"forceplates.txt\"").replace("\"format\":\"c3d\"", "\"format\":\"v3d\"");
    let e = kneeload::input::description::Description::from_json(&text, "auto.json").unwrap_err().to_string();
    assert!(e.contains("force_plates.plates") && e.contains("only a C3D file describes its own plates"), "{e}");
}

#[test]
fn subject01_through_c3d_gives_opensim_s_walk_the_same_loads_and_a_c3d_session_runs_in_batch() {
    let Some(_) = shared("subject01-walk") else { return };
    let dir = temp("subject01");
    let c3d = dir.join("session");
    to_c3d("subject01-walk/kneeload.json", &c3d);
    let (a, b) = (dir.join("text-run"), dir.join("c3d-run"));
    run_ok(&["run", fixture("subject01-walk/kneeload.json").to_str().unwrap(), "--out", a.to_str().unwrap()]);
    run_ok(&["run", c3d.to_str().unwrap(), "--out", b.to_str().unwrap()]);
    // Not to rounding here: OpenSim's ground torques have horizontal parts (up to 7 N·m), which
    // a plate cannot show at its centre of pressure; through C3D's six channels the same wrench
    // comes back as a shifted centre of pressure with a vertical free moment, and the 10 Hz
    // filter then smooths a slightly different signal. Peaks agree within 1 %.
    let (d, at) = largest_load_difference(&a, &b, 5);
    println!("subject01: largest contact-force difference text vs C3D {d:.2e} xBW ({at})");
    assert!(d < 0.05, "{d} at {at}");
    let peak = |dir: &Path, col: &str| {
        let (h, rows) = frames(dir);
        let c = h.iter().position(|n| n == col).unwrap();
        rows.iter().map(|r| r[c]).fold(0.0, f64::max)
    };
    for col in ["left_knee_total_bw", "right_knee_total_bw"] {
        let (p, q) = (peak(&a, col), peak(&b, col));
        println!("subject01 {col} peak: text {p:.3}, C3D {q:.3} xBW");
        assert!((p - q).abs() < 0.01 * p, "{col}: {p} vs {q}");
    }
    // A session folder of C3D walks: three trials sharing the static C3D.
    for k in 1..=3 {
        std::fs::copy(c3d.join("motion.c3d"), c3d.join(format!("walk{k}.c3d"))).unwrap();
    }
    let desc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(c3d.join("kneeload.json")).unwrap()).unwrap();
    std::fs::remove_file(c3d.join("kneeload.json")).unwrap();
    std::fs::remove_file(c3d.join("motion.c3d")).unwrap();
    let mut shared_part = desc.clone();
    let o = shared_part.as_object_mut().unwrap();
    o.remove("motion");
    o["force_plates"].as_object_mut().unwrap().remove("file");
    let trials: Vec<serde_json::Value> = (1..=3)
        .map(|k| {
            serde_json::json!({
                "motion": { "file": format!("walk{k}.c3d"), "format": "c3d" },
                "force_plates": { "file": format!("walk{k}.c3d") }
            })
        })
        .collect();
    let session = serde_json::json!({ "kneeload_session": 1, "shared": shared_part, "trials": trials });
    std::fs::write(c3d.join("kneeload-session.json"), serde_json::to_string_pretty(&session).unwrap()).unwrap();
    let out = dir.join("batch");
    let stdout = run_ok(&["batch", c3d.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let last = stdout.lines().last().unwrap();
    println!("{last}");
    assert!(last.starts_with("batch_trials=3 batch_frames=453 "), "{last}");
    let summary = std::fs::read_to_string(out.join("session_summary.csv")).unwrap();
    assert!(summary.lines().count() >= 5, "{summary}");
    let cycles = std::fs::read_to_string(out.join("session_gait_cycles.csv")).unwrap();
    println!("{cycles}");
    assert_eq!(cycles.lines().filter(|l| l.contains(",true,")).count(), 6, "one complete cycle a side in each walk");
    // Each trial's numbers are the single run's.
    for k in 1..=3 {
        assert_eq!(
            std::fs::read_to_string(out.join(format!("walk{k}.frames.csv"))).unwrap(),
            std::fs::read_to_string(b.join("frames.csv")).unwrap()
        );
    }
}

/// A small valid C3D (markers and one plate with an EMG channel), as bytes.
fn small_c3d(dir: &Path) -> Vec<u8> {
    let n = 30;
    let corners = plate_corners(Vec3::new(0.4, 0.3, 0.0), 0.0, 0.0);
    let force: Vec<Vec3> = (0..n * 2).map(|i| Vec3::new(5.0, 2.0, 400.0 + i as f64)).collect();
    let plate = PlateRecord {
        corners,
        depth_m: 0.04,
        force,
        cop: vec![Vec3::new(0.4, 0.3, 0.0); n * 2],
        free_moment: vec![Vec3::zeros(); n * 2],
        output: PlateOutput::SixComponent,
    };
    let markers = (0..4).map(|m| (format!("M{m}"), (0..n).map(|f| Vec3::new(m as f64 * 0.1, 0.01 * f as f64, 1.0)).collect())).collect();
    let record = C3dRecord {
        point_rate_hz: 100.0,
        markers,
        analog_per_frame: 2,
        plates: vec![plate],
        channels: vec![("EMG1".into(), "V".into(), vec![1e-4; n * 2])],
        events: vec![],
    };
    let path = dir.join("small.c3d");
    write(&path, &record).unwrap();
    std::fs::read(&path).unwrap()
}

#[test]
fn broken_c3d_files_are_refused_with_what_is_wrong_and_where() {
    let dir = temp("broken");
    let good = small_c3d(&dir);
    assert!(FileFormat::C3d.parse_bytes(&good, "good.c3d").is_ok());
    assert!(FileFormat::C3dAnalog.parse_bytes(&good, "good.c3d").is_ok());
    let param_blocks = good[512 + 2] as usize;
    let data_start = (param_blocks + 1) * 512;
    let patched = |f: &dyn Fn(&mut Vec<u8>)| {
        let mut b = good.clone();
        f(&mut b);
        b
    };
    let nmm = good.windows(3).position(|w| w == b"Nmm").expect("a moment unit");
    let cases: Vec<(&str, Vec<u8>, FileFormat, &str)> = vec![
        ("empty", vec![], FileFormat::C3d, "truncated: 0 bytes"),
        ("header only", good[..512].to_vec(), FileFormat::C3d, "truncated: the parameter section should start at byte 513"),
        ("cut inside the parameters", good[..512 + 300].to_vec(), FileFormat::C3d, "truncated: the parameter section has"),
        ("cut inside the data", good[..data_start + 700].to_vec(), FileFormat::C3d, "truncated"),
        ("cut inside the data (analog)", good[..data_start + 700].to_vec(), FileFormat::C3dAnalog, "truncated"),
        ("no C3D key", patched(&|b| b[1] = 0x41), FileFormat::C3d, "not a C3D file: the header's second byte is 65"),
        ("parameter block 1", patched(&|b| b[0] = 1), FileFormat::C3d, "wrong parameter block"),
        ("parameter section of 0 blocks", patched(&|b| b[512 + 2] = 0), FileFormat::C3d, "wrong parameter block"),
        ("garbage parameters", patched(&|b| b[516..760].iter_mut().for_each(|x| *x = 0xA7)), FileFormat::C3d, "parameter"),
        ("wrong processor type", patched(&|b| b[512 + 3] = 99), FileFormat::C3d, "wrong processor type 99 (parameter section, byte 516)"),
        (
            "moment channel in kgf",
            patched(&|b| b[nmm..nmm + 3].copy_from_slice(b"kgf")),
            FileFormat::C3dAnalog,
            "is in \"kgf\", expected N·mm or N·m",
        ),
        ("text as C3D", b"PathFileType\t4\t(X/Y/Z)\tm.trc\n".to_vec(), FileFormat::C3d, "not a C3D file"),
        ("C3D as TRC", good.clone(), FileFormat::Trc, "this is a C3D file: give its format as \"c3d\""),
    ];
    for (what, bytes, format, expected) in cases {
        let e = match format.parse_bytes(&bytes, "trial.c3d") {
            Ok(_) => panic!("{what}: read without complaint"),
            Err(e) => e,
        };
        assert_eq!(e.file, "trial.c3d", "{what}");
        assert!(e.message.contains(expected), "{what}: \"{}\" lacks \"{expected}\"", e.message);
        println!("{what:<32} {}", e.message);
    }
}

#[test]
fn damaged_c3d_bytes_never_crash_the_reader() {
    // Every byte of the header and the parameter section set to a few values, and cuts at
    // every 37th length: a result or an error each time, and no panic inside the parser (the
    // native reader would turn one into an error, but in the page's wasm a panic stops the
    // worker), so the reader's own checks must catch what the parser does not.
    static PANICS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    std::panic::set_hook(Box::new(|info| {
        PANICS.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
        eprintln!("panic: {info}");
    }));
    let dir = temp("fuzz");
    let good = small_c3d(&dir);
    let end = 512 * (1 + good[514] as usize);
    let mut errors = 0;
    for at in 0..end {
        for v in [0u8, 1, 0x7F, 0x80, 0xFF] {
            let mut b = good.clone();
            b[at] = v;
            for f in [FileFormat::C3d, FileFormat::C3dAnalog] {
                let before = PANICS.load(std::sync::atomic::Ordering::SeqCst);
                errors += usize::from(f.parse_bytes(&b, "f.c3d").is_err());
                if PANICS.load(std::sync::atomic::Ordering::SeqCst) > before {
                    eprintln!("byte {at} = {v} ({})", f.name());
                }
            }
        }
    }
    for len in (0..good.len()).step_by(37) {
        assert!(FileFormat::C3d.parse_bytes(&good[..len], "f.c3d").is_err() || len >= end, "cut at {len} read as whole");
    }
    println!("{errors} of {} damaged readings refused", end * 10);
    let _ = std::panic::take_hook();
    assert_eq!(PANICS.load(std::sync::atomic::Ordering::SeqCst), 0, "panics inside the C3D parser");
}

#[test]
fn events_marked_in_a_c3d_are_the_gait_events_and_make_the_cycles() {
    let Some(_) = shared("subject01-walk") else { return };
    let dir = temp("events");
    let plain = dir.join("plain");
    to_c3d("subject01-walk/kneeload.json", &plain);
    let analysed = dir.join("plain-analyse");
    run_ok(&["analyse", plain.to_str().unwrap(), "--out", analysed.to_str().unwrap()]);
    let detected = std::fs::read_to_string(analysed.join("gait_events.csv")).unwrap();
    // The lab's marks: the plates' events, the right foot strikes two frames (1/30 s) later, as
    // a clinician's own marking might differ.
    let mut trial = common::trial(&plain);
    let rate = trial.motion.rate_hz;
    trial.motion.events = detected
        .lines()
        .skip(1)
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            let shift = if c[1] == "right" && c[2] == "foot_strike" { 2.0 / rate } else { 0.0 };
            let label = if c[2] == "foot_strike" { "Foot Strike" } else { "Foot Off" };
            let context = if c[1] == "left" { "Left" } else { "Right" };
            kneeload::io::FileEvent { context: context.into(), label: label.into(), time_s: c[3].parse::<f64>().unwrap() / rate + shift }
        })
        .collect();
    assert_eq!(trial.motion.events.len(), 8);
    let marked = dir.join("marked");
    kneeload::files::write_trial_c3d(&trial, &marked, &PlateOutput::SixComponent).unwrap();
    // Read back from the file: the same events.
    let bytes = std::fs::read(marked.join("motion.c3d")).unwrap();
    let sf = FileFormat::C3d.parse_bytes(&bytes, "motion.c3d").unwrap();
    assert_eq!(sf.events.len(), 8);
    for (a, b) in sf.events.iter().zip({
        let mut e = trial.motion.events.clone();
        e.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
        e
    }) {
        assert_eq!((a.context.as_str(), a.label.as_str()), (b.context.as_str(), b.label.as_str()));
        assert!((a.time_s - b.time_s).abs() < 1e-6);
    }
    let out = dir.join("marked-analyse");
    let lines = run_ok(&["analyse", marked.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(lines.contains("8 gait events (8 marked in the motion file, 0 from the force plates, 0 from the kinematics)"), "{lines}");
    let events = std::fs::read_to_string(out.join("gait_events.csv")).unwrap();
    assert!(events.lines().skip(1).all(|l| l.ends_with(",marked_in_file")), "{events}");
    let cycles = std::fs::read_to_string(out.join("gait_cycles.csv")).unwrap();
    // The right cycle now runs from frame 39 to 113 (the plates': 37 to 111); the left is kept.
    assert!(cycles.contains("motion.c3d,right,39,113,85,"), "{cycles}");
    assert!(cycles.contains("motion.c3d,left,75,148,122,"), "{cycles}");
}

#[test]
fn a_c3d_without_plates_named_for_the_plates_is_refused_not_run_without_ground_reactions() {
    let dir = temp("noplates");
    let c3d = dir.join("c3d");
    to_c3d("demo-child/kneeload-plates.json", &c3d);
    // The static C3D has markers and no plates.
    let d = std::fs::read_to_string(c3d.join("kneeload.json"))
        .unwrap()
        .replace("\"file\": \"motion.c3d\",\n    \"format\": \"c3d-analog\"", "\"file\": \"static.c3d\",\n    \"format\": \"c3d-analog\"");
    assert!(d.contains("\"file\": \"static.c3d\",\n    \"format\": \"c3d-analog\""), "{d}");
    std::fs::write(c3d.join("kneeload.json"), d).unwrap();
    let o = kneeload(&["run", c3d.to_str().unwrap(), "--out", dir.join("out").to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(err.contains("static.c3d: no analog data"), "{err}");
    // A C3D with EMG channels and no plates.
    let frames = 2301;
    let emg_only = C3dRecord {
        point_rate_hz: 100.0,
        markers: vec![("M1".into(), vec![Vec3::new(0.1, 0.2, 0.3); frames])],
        analog_per_frame: 10,
        plates: vec![],
        channels: vec![("EMG1".into(), "V".into(), vec![1e-4; frames * 10])],
        events: vec![],
    };
    write(&c3d.join("emg.c3d"), &emg_only).unwrap();
    let mut d: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(c3d.join("kneeload.json")).unwrap()).unwrap();
    d["force_plates"] = serde_json::json!({ "file": "emg.c3d", "format": "c3d" });
    std::fs::write(c3d.join("kneeload.json"), d.to_string()).unwrap();
    let o = kneeload(&["run", c3d.to_str().unwrap(), "--out", dir.join("out").to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(err.contains("emg.c3d: holds no force plates (FORCE_PLATFORM:USED is 0 or absent)"), "{err}");
}

#[test]
fn a_subject_prefix_is_dropped_and_a_model_s_output_points_are_not_markers() {
    // Nexus writes `Jo:LASI` and, beside the markers, Plug-in Gait's angles and kinetics as
    // points named in POINT:ANGLES, POINT:MOMENTS ...
    let dir = temp("outputs");
    let n = 10;
    let markers: Vec<(String, Vec<Vec3>)> = ["Jo:LASI", "Jo:RASI", "Jo:SACR", "Jo:LKneeAngles", "Jo:LKneeMoment"]
        .iter()
        .enumerate()
        .map(|(k, l)| (l.to_string(), vec![Vec3::new(0.1 * k as f64 + 0.1, 0.9, 0.2); n]))
        .collect();
    let path = dir.join("pig.c3d");
    write(&path, &C3dRecord { point_rate_hz: 100.0, markers, analog_per_frame: 1, ..Default::default() }).unwrap();
    let mut c = c3dio::C3d::load(path.to_str().unwrap()).unwrap();
    c.parameters.insert("POINT", "ANGLES", c3dio::Parameter::strings(vec!["Jo:LKneeAngles".into()]));
    c.parameters.insert("POINT", "MOMENTS", c3dio::Parameter::strings(vec!["Jo:LKneeMoment".into()]));
    c.write(path.to_str().unwrap()).unwrap();
    let mut bytes = std::fs::read(&path).unwrap();
    bytes.resize(bytes.len().div_ceil(512) * 512, 0);
    let sf = FileFormat::C3d.parse_bytes(&bytes, "pig.c3d").unwrap();
    assert_eq!(sf.signals.iter().map(|s| s.name.as_str()).collect::<Vec<_>>(), ["LASI", "RASI", "SACR"]);
    assert_eq!(sf.header.get("MODEL_OUTPUT_POINTS").map(String::as_str), Some("2"));
}

#[test]
fn force_platform_zero_subtracts_the_amplifiers_offset_and_a_loaded_window_is_refused() {
    // A type-2 plate whose amplifiers read an offset o on every channel; frames 1-3 unloaded
    // (ZERO 1 3), frames 4-10 a foot's load f at plate (x0, y0) on the surface, 40 mm above the
    // transducer origin: M = (P - O) × f (N·mm). Subtracting the window's mean must give the
    // foot's load back exactly; keeping the channels gives load + offset.
    let dir = temp("zero");
    let f = Vec3::new(30.0, -20.0, 650.0);
    let (x0, y0) = (0.06, -0.04);
    let m = (Vec3::new(x0, y0, 0.0) - Vec3::new(0.0, 0.0, 0.040)).cross(&f) * 1e3;
    let load = [f.x, f.y, f.z, m.x, m.y, m.z];
    let names = ["Fx", "Fy", "Fz", "Mx", "My", "Mz"];
    let units = ["N", "N", "N", "Nmm", "Nmm", "Nmm"];
    let channels: Vec<(&str, &str, f64)> = (0..6).map(|i| (names[i], units[i], 0.0)).collect();
    let path = dir.join("zero.c3d");
    let read = |offset: [f64; 6], zero: [u16; 2], baseline: PlateBaseline| {
        let value = move |frame: usize, c: usize| offset[c] + if frame >= 3 { load[c] } else { 0.0 };
        raw_plate_c3d_with(&path, c3dio::ForcePlatformType::Type2, &channels, LEVEL_CORNERS, [0.0, 0.0, -40.0], None, zero, &value);
        let options = ParseOptions { plate_baseline: baseline };
        FileFormat::C3dAnalog.parse_bytes_with(&std::fs::read(&path).unwrap(), "zero.c3d", options)
    };
    let at = |sf: &kneeload::io::SignalFile, frame: usize| {
        (sf.vector3("FORCE:FP1").unwrap()[frame], sf.vector3("COFP:FP1").unwrap()[frame], sf.header["FP1:BASELINE"].clone())
    };
    let truth_grf = -(level_plate_to_lab(f) - level_plate_to_lab(Vec3::zeros()));
    let truth_cop = level_plate_to_lab(Vec3::new(x0, y0, 0.0));
    let big = [12.0, -7.0, 150.0, 900.0, -400.0, 250.0];
    let small = [2.0, 1.0, -8.0, 50.0, 30.0, -20.0];

    // Subtracted: the foot's load and centre of pressure, before and after the foot lands.
    for (offset, baseline) in [(big, PlateBaseline::Subtract), (small, PlateBaseline::Auto), (small, PlateBaseline::Subtract)] {
        let sf = read(offset, [1, 3], baseline).unwrap();
        let (grf, cop, note) = at(&sf, 6);
        assert!((grf - truth_grf).norm() < 1e-3, "{baseline:?}: {grf:?}, expected {truth_grf:?}");
        assert!((cop - truth_cop).norm() < 1e-6, "{baseline:?}: centre of pressure {cop:?}, expected {truth_cop:?}");
        assert!(at(&sf, 1).0.norm() < 1e-3, "{baseline:?}: unloaded frame reads {:?}", at(&sf, 1).0);
        assert!(note.starts_with("subtracted: frames 1 to 3"), "{note}");
        assert_eq!(sf.header["FORCE_PLATFORM:ZERO"], "1 3");
    }
    // Kept: the offset stays in the load (the plates said to be zeroed already, or ZERO 0 0).
    for (zero, baseline) in [([1, 3], PlateBaseline::Keep), ([0, 0], PlateBaseline::Auto)] {
        let sf = read(small, zero, baseline).unwrap();
        let (grf, _, note) = at(&sf, 6);
        let offset_grf = -(level_plate_to_lab(f + Vec3::new(small[0], small[1], small[2])) - level_plate_to_lab(Vec3::zeros()));
        assert!((grf - offset_grf).norm() < 1e-3, "{zero:?} {baseline:?}: {grf:?}, expected {offset_grf:?}");
        assert!(note.starts_with("kept as stored"), "{note}");
    }
    // Auto refuses a window that carries a load, whether an offset this large or a foot.
    let e = read(big, [1, 3], PlateBaseline::Auto).unwrap_err().to_string();
    assert!(
        e.contains("zero.c3d")
            && e.contains("force plate 1")
            && e.contains("frames 1 to 3")
            && e.contains("150 N")
            && e.contains("\"keep\"")
            && e.contains("\"subtract\""),
        "{e}"
    );
    let e = read([0.0; 6], [4, 10], PlateBaseline::Auto).unwrap_err().to_string();
    assert!(e.contains("frames 4 to 10") && e.contains("650 N"), "{e}");
    // A ZERO that names no frames of the file is refused unless the channels are kept.
    let e = read(small, [5, 3], PlateBaseline::Auto).unwrap_err().to_string();
    assert!(e.contains("FORCE_PLATFORM:ZERO is 5 3") && e.contains("frames 1 to 10"), "{e}");
    assert!(read(small, [5, 3], PlateBaseline::Keep).is_ok());
    // A last frame past the end is the end (the default 1 10 on a shorter file).
    let sf = read(small, [1, 30], PlateBaseline::Subtract).unwrap();
    assert!(at(&sf, 6).2.starts_with("subtracted: frames 1 to 10"), "{}", at(&sf, 6).2);
}
