//! Files in and out: scenario TOML, design JSON/TOML with `--set` overrides, and the helpers that
//! turn every bad input into one line naming the file, key or value (host/FORMATS.md).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use cropdust_core::geodetic::Geodetic;
use cropdust_core::scenario::{DragLaw, Geometry, LogLaw, Nozzle};
use cropdust_core::spectrum::Classes;
use cropdust_core::{
    Design, Horizon, NVARS, Noise, Nozzles, Scenario, Scheme, Spectrum, VAR_NAMES, Waste,
};
use serde::Deserialize;

use crate::cli_error::CliError;

/// The built-in scenarios: name and one-line description.
pub const BUILTIN: [(&str, &str); 3] = [
    ("seed", "MODEL.md sections 1-7 as written (the default)"),
    (
        "script",
        "the seed's MATLAB script choices: octant spray noise, everything stops at T (truncate)",
    ),
    (
        "drone",
        "a small spray drone over crop rows (MODEL.md 8): log-normal droplets, log-law crosswind, sphere drag",
    ),
];

/// A built-in scenario by name (the core's settings; [`builtin_host`] adds the drone's plants).
pub fn builtin(name: &str) -> Option<Scenario<f64>> {
    match name {
        "seed" => Some(Scenario::seed()),
        "script" => {
            let mut s = Scenario::seed();
            s.noise = Noise::Octant;
            s.horizon = Horizon::Truncate;
            Some(s)
        }
        "drone" => Some(drone_scenario()),
        _ => None,
    }
}

/// A built-in scenario by name with its explicit target points (the drone's plant grid).
pub fn builtin_host(name: &str) -> Option<HostScenario> {
    let mut scenario = builtin(name)?;
    let points = (name == "drone").then(drone_plants);
    if let Some(p) = &points {
        scenario.targets.count = p.len() as u32;
    }
    Some(HostScenario {
        source: name.to_string(),
        base: name.to_string(),
        scenario,
        points,
        geo: None,
    })
}

/// The drone's plant grid (MODEL.md 8): rows 0.75 m apart across the track (x from -6 to 6 m),
/// plants 0.5 m apart along them (y from 0 to 30 m): 17 rows of 61, 1037 plants, filling the
/// 12 m x 30 m rectangle ahead of the drone's start positions.
pub const DRONE_FIELD: ([f64; 2], [f64; 2], [f64; 2]) = ([-6.0, 0.0], [6.0, 30.0], [0.75, 0.5]);

/// The points of [`DRONE_FIELD`], row by row.
pub fn drone_plants() -> Vec<[f64; 2]> {
    let ([x0, y0], [x1, y1], [dx, dy]) = DRONE_FIELD;
    let nx = ((x1 - x0) / dx).round() as usize + 1;
    let ny = ((y1 - y0) / dy).round() as usize + 1;
    (0..nx)
        .flat_map(|i| (0..ny).map(move |j| [x0 + i as f64 * dx, y0 + j as f64 * dy]))
        .collect()
}

/// The built-in `drone` (MODEL.md 8): a small spray drone of the DJI Agras class. T = 5 s;
/// droplets log-normal with gsd 1.5 (the design's R the volume median radius, MODEL.md 10);
/// sphere drag (MODEL.md 12); a log-law crosswind u_star = 0.3 m/s, z0 = 0.05 m towards +x
/// (across the track, which is +y), no constant wind; plants of radius 0.15 m ([`drone_plants`]);
/// splatter beta 40 as in the seed; a budget of 4000 weighted parcels (the physical count is
/// about 1e8 droplets); the adaptive scheme with the tolerances [`DRONE_ATOL`]. The aircraft
/// is [`drone_geometry`]: a boom of 4 nozzles across 2 m below the rotors. Bounds:
/// [`drone_bounds`].
pub fn drone_scenario() -> Scenario<f64> {
    let mut s = Scenario::<f64>::seed();
    s.physics.drag = DragLaw::Sphere;
    s.wind = cropdust_core::scenario::Wind {
        constant: [0.0; 3],
        log_law: Some(LogLaw {
            u_star: 0.3,
            z0: 0.05,
            direction: 0.0,
        }),
    };
    s.target_radius = 0.15;
    s.t_total = 5.0;
    s.geometry = drone_geometry();
    s.parcel_budget = Some(4000);
    s.spectrum = Spectrum::LogNormal { gsd: 1.5 };
    s.scheme = Scheme::Dp54 {
        atol_pos: DRONE_ATOL,
        atol_vel: DRONE_ATOL,
        dt_init: 0.02,
        dt_max: 0.5,
    };
    s
}

/// The drone's integration tolerances `atol_pos` (m) and `atol_vel` (m/s), tighter than the
/// seed's 2e-6: its smallest droplets fly for up to a minute, and at 2e-6 some of them ended
/// 1.8-1.9 ms off the f64 reference's flight time (MODEL.md 1's bar is 1 ms). At 2e-7 the
/// crosscheck over 12 designs is within 5.1e-4 s (f32 core) and 2.9e-4 s (f64 core), for 1.55x
/// the step attempts of the seed's tolerance (measured on the design at the centre of the
/// bounds: 152 against 98 per parcel).
pub const DRONE_ATOL: f64 = 2e-7;

/// The drone's geometry (MODEL.md 2, 8; offsets from the centre, x right, y forward, z up, m):
/// body points hub `(0, 0, 0)`, four rotors at `(+-1, +-1, 0)`, a nose mark `(0, 0.4, 0)`, the
/// boom's centre and ends 0.5 m below the hub `(0, 0, -0.5)`, `(+-1, 0, -0.5)`, with lines hub to
/// rotors, to the nose and down to the boom, and along the boom; four nozzles 0.5 m apart across
/// the 2 m boom (x = -0.75, -0.25, 0.25, 0.75 m), each 0.1 m long pointing down from the boom
/// (root z = -0.5 m, tip z = -0.6 m), all spraying, equal shares (parcel k leaves nozzle
/// k mod 4).
pub fn drone_geometry() -> Geometry<f64> {
    let body = [
        [0.0, 0.0, 0.0],
        [-1.0, 1.0, 0.0],
        [1.0, 1.0, 0.0],
        [-1.0, -1.0, 0.0],
        [1.0, -1.0, 0.0],
        [0.0, 0.4, 0.0],
        [0.0, 0.0, -0.5],
        [-1.0, 0.0, -0.5],
        [1.0, 0.0, -0.5],
    ];
    let lines = [[0, 1], [0, 2], [0, 3], [0, 4], [0, 5], [0, 6], [7, 8]];
    let nozzles = [-0.75, -0.25, 0.25, 0.75].map(|x| Nozzle {
        root: [x, 0.0, -0.5],
        tip: [x, 0.0, -0.6],
        spray: true,
        share: 1,
    });
    Geometry::new(&body, &lines, &nozzles).expect("the drone geometry fits the capacities")
}

/// The drone's design bounds (MODEL.md 8), in `Design::from_array` order: v_plane 2-10 m/s,
/// omega -0.2..0.2 rad/s, start x -6..6 m and y -15..0 m (the pass crosses the field: at 2-10
/// m/s for 5 s it flies 10-50 m from there), r_z 2-5 m, R 50-250 um, A 0-0.5, T_i 0..T/4,
/// T_f T/4..T, zeta 1e-5..5e-4 m^3/s, v_drop 5-30 m/s.
pub fn drone_bounds(t_total: f64) -> [(f64, f64); NVARS] {
    let q = 0.25 * t_total;
    [
        (2.0, 10.0),
        (-0.2, 0.2),
        (-0.2, 0.2),
        (-0.2, 0.2),
        (-6.0, 6.0),
        (-15.0, 0.0),
        (2.0, 5.0),
        (50.0e-6, 250.0e-6),
        (0.0, 0.5),
        (0.0, q),
        (q, t_total),
        (1.0e-5, 5.0e-4),
        (5.0, 30.0),
    ]
}

/// The design bounds of a host scenario: the drone's for the built-in `drone`, the seed bounds
/// for its T otherwise (a scenario file has the seed bounds; `optimize --bound` overrides).
pub fn scenario_bounds(h: &HostScenario) -> [(f64, f64); NVARS] {
    if h.base == "drone" {
        drone_bounds(h.scenario.t_total)
    } else {
        h.scenario.bounds()
    }
}

/// A scenario as the host uses it: the core's settings plus, optionally, an explicit list of
/// target points that replaces the disk field.
#[derive(Clone, Debug)]
pub struct HostScenario {
    /// Where it came from (`seed`, or the file name), for reports.
    pub source: String,
    /// The built-in it is based on (its own name, a file's `base`, `seed` by default): the
    /// design bounds are that built-in's ([`scenario_bounds`]).
    pub base: String,
    /// The core's settings.
    pub scenario: Scenario<f64>,
    /// Explicit target points (x, y), m; `None`: the disk field of `scenario.targets`.
    pub points: Option<Vec<[f64; 2]>>,
    /// The geodetic reference point (`[reference]`) and the GeoJSON file the points were read
    /// from, when the scenario gives them.
    pub geo: Option<GeoSource>,
}

/// A scenario's geodetic settings: the reference point of the local frame (MODEL.md 11; the
/// model frame's origin) and, optionally, the GeoJSON target file read about it.
#[derive(Clone, Debug, PartialEq)]
pub struct GeoSource {
    /// The reference point (`[reference] lat, lon, alt`).
    pub reference: Geodetic,
    /// The GeoJSON file (`targets.geojson`, as an absolute path) and the polygon grid spacing
    /// (`targets.spacing`, m).
    pub geojson: Option<(PathBuf, Option<f64>)>,
}

/// Loads a scenario: `None` gives the built-in `seed`; a path naming a built-in (`seed`,
/// `script`) that is not an existing file gives that built-in; anything else is read as a TOML
/// file. Explicit target lists are refused here (they need [`load_host_scenario`]).
/// (The API for `optimize`, whose owner wires it in.)
#[allow(dead_code)]
pub fn load_scenario(name_or_file: Option<&Path>) -> Result<Scenario<f64>, CliError> {
    let h = load_host_scenario(name_or_file)?;
    if h.points.is_some() {
        return Err(CliError::input(format!(
            "scenario {}: an explicit target list is not supported here (use a disk field)",
            h.source
        )));
    }
    Ok(h.scenario)
}

/// Loads a scenario with its explicit target points, if any (see [`load_scenario`]).
pub fn load_host_scenario(name_or_file: Option<&Path>) -> Result<HostScenario, CliError> {
    let Some(p) = name_or_file else {
        return Ok(HostScenario {
            source: "seed".into(),
            base: "seed".into(),
            scenario: Scenario::seed(),
            points: None,
            geo: None,
        });
    };
    if !p.exists()
        && let Some(h) = p.to_str().and_then(builtin_host)
    {
        return Ok(h);
    }
    let text = read_text(p, "scenario file")?;
    parse_scenario(&text, p)
}

/// Reads a whole text file, or says which file could not be read and why.
pub fn read_text(p: &Path, what: &str) -> Result<String, CliError> {
    std::fs::read_to_string(p)
        .map_err(|e| CliError::input(format!("{what} {}: cannot read: {e}", p.display())))
}

/// Writes a whole file, or says which file could not be written and why.
pub fn write_text(p: &Path, text: &str) -> Result<(), CliError> {
    std::fs::write(p, text)
        .map_err(|e| CliError::input(format!("{}: cannot write: {e}", p.display())))
}

/// One line for a TOML parse error: file, line, the line's text and the parser's message.
fn toml_error(p: &Path, text: &str, e: &toml::de::Error) -> CliError {
    let mut msg = format!("{}", p.display());
    if let Some(span) = e.span() {
        let start = span.start.min(text.len());
        let line_no = text[..start].matches('\n').count() + 1;
        let line = text.lines().nth(line_no - 1).unwrap_or("").trim();
        msg.push_str(&format!(": line {line_no} ({line})"));
    }
    msg.push_str(": ");
    msg.push_str(e.message().trim());
    CliError::input(msg)
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct PhysicsFile {
    g: Option<f64>,
    rho_a: Option<f64>,
    rho_p: Option<f64>,
    mu_f: Option<f64>,
    drag: Option<DragName>,
}

/// `physics.drag` (MODEL.md 1 and 12).
#[derive(Deserialize, Clone, Copy)]
#[serde(rename_all = "lowercase")]
enum DragName {
    Chow,
    Sphere,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LogLawFile {
    u_star: f64,
    z0: f64,
    direction: f64,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct WindFile {
    x: Option<f64>,
    y: Option<f64>,
    z: Option<f64>,
    log_law: Option<LogLawFile>,
}

#[derive(Deserialize, Clone, Copy)]
#[serde(rename_all = "lowercase")]
enum TargetKind {
    Disk,
    Points,
    Geojson,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ReferenceFile {
    lat: f64,
    lon: f64,
    alt: Option<f64>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct TargetsFile {
    kind: Option<TargetKind>,
    count: Option<u32>,
    centre: Option<[f64; 2]>,
    radius: Option<f64>,
    seed: Option<u64>,
    points: Option<Vec<[f64; 2]>>,
    file: Option<PathBuf>,
    geojson: Option<PathBuf>,
    spacing: Option<f64>,
}

#[derive(Deserialize, Clone, Copy)]
#[serde(rename_all = "lowercase")]
enum HorizonKind {
    Follow,
    Truncate,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct HorizonFile {
    kind: HorizonKind,
    max_flight_time: Option<f64>,
}

#[derive(Deserialize, Clone, Copy)]
#[serde(rename_all = "lowercase")]
enum SchemeKind {
    Euler,
    Rk4,
    Dp54,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SchemeFile {
    kind: SchemeKind,
    dt: Option<f64>,
    atol_pos: Option<f64>,
    atol_vel: Option<f64>,
    dt_init: Option<f64>,
    dt_max: Option<f64>,
}

#[derive(Deserialize, Clone, Copy)]
#[serde(rename_all = "lowercase")]
enum NoiseName {
    Isotropic,
    Octant,
}

#[derive(Deserialize, Clone, Copy)]
#[serde(rename_all = "lowercase")]
enum NozzlesName {
    Centre,
    All,
}

/// `[aircraft]` (MODEL.md 2): body points, drawing lines and `[[aircraft.nozzle]]`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct AircraftFile {
    body: Option<Vec<[f64; 3]>>,
    lines: Option<Vec<[u8; 2]>>,
    nozzle: Option<Vec<NozzleFile>>,
}

/// One `[[aircraft.nozzle]]`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct NozzleFile {
    root: [f64; 3],
    tip: [f64; 3],
    spray: Option<bool>,
    share: Option<u16>,
}

#[derive(Deserialize, Clone, Copy)]
#[serde(rename_all = "lowercase")]
enum SpectrumKind {
    Mono,
    Lognormal,
    Table,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SpectrumFile {
    kind: SpectrumKind,
    gsd: Option<f64>,
    classes: Option<Vec<[f64; 2]>>,
    #[serde(rename = "scale_with_R")]
    scale_with_r: Option<bool>,
}

#[derive(Deserialize, Clone, Copy)]
#[serde(rename_all = "lowercase")]
enum WasteName {
    Parcels,
    Volume,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct ScenarioFile {
    /// Start from this built-in (default `seed`); every other key overrides it.
    base: Option<String>,
    #[serde(rename = "T")]
    t_total: Option<f64>,
    target_radius: Option<f64>,
    beta: Option<f64>,
    w1: Option<f64>,
    w2: Option<f64>,
    noise: Option<NoiseName>,
    nozzles: Option<NozzlesName>,
    aircraft: Option<AircraftFile>,
    coordinated: Option<bool>,
    noise_seed: Option<u64>,
    parcel_budget: Option<u32>,
    max_steps_per_parcel: Option<u32>,
    waste: Option<WasteName>,
    physics: Option<PhysicsFile>,
    spectrum: Option<SpectrumFile>,
    wind: Option<WindFile>,
    targets: Option<TargetsFile>,
    reference: Option<ReferenceFile>,
    horizon: Option<HorizonFile>,
    scheme: Option<SchemeFile>,
}

/// Rewrites a core validation error as the CLI's (the core names the file's keys).
fn core_error(source: &str, e: cropdust_core::Error) -> CliError {
    CliError::input(format!("{source}: {e}"))
}

/// Parses scenario TOML text (`p` names the file in errors and anchors a relative
/// `targets.file`).
pub fn parse_scenario(text: &str, p: &Path) -> Result<HostScenario, CliError> {
    let f: ScenarioFile = toml::from_str(text).map_err(|e| toml_error(p, text, &e))?;
    let src = p.display().to_string();
    let bad = |m: String| CliError::input(format!("{src}: {m}"));
    // The base built-in with its target points (the drone's plants) and design bounds: a file
    // that leaves the targets out keeps the base's.
    let base = match f.base.as_deref() {
        None => builtin_host("seed"),
        Some(b) => builtin_host(b),
    }
    .ok_or_else(|| {
        bad(format!(
            "base = {:?} is not a built-in scenario (expected one of: {})",
            f.base.as_deref().unwrap_or_default(),
            BUILTIN.map(|b| b.0).join(", ")
        ))
    })?;
    let base_disk = builtin(&base.base).map(|b| b.targets);
    let mut s = base.scenario;
    let set = |dst: &mut f64, v: Option<f64>| {
        if let Some(v) = v {
            *dst = v;
        }
    };
    set(&mut s.t_total, f.t_total);
    set(&mut s.target_radius, f.target_radius);
    set(&mut s.beta, f.beta);
    set(&mut s.w1, f.w1);
    set(&mut s.w2, f.w2);
    if let Some(n) = f.noise {
        s.noise = match n {
            NoiseName::Isotropic => Noise::Isotropic,
            NoiseName::Octant => Noise::Octant,
        };
    }
    match (f.nozzles, f.aircraft) {
        (Some(_), Some(_)) => {
            return Err(bad(
                "give nozzles (the seed aircraft's presets) or [aircraft], not both".into(),
            ));
        }
        (Some(n), None) => {
            s.geometry = Geometry::seed(match n {
                NozzlesName::Centre => Nozzles::Centre,
                NozzlesName::All => Nozzles::All,
            });
        }
        (None, Some(a)) => s.geometry = geometry_from_file(a, &s.geometry).map_err(bad)?,
        (None, None) => {}
    }
    if let Some(c) = f.coordinated {
        s.coordinated = c;
    }
    if let Some(n) = f.noise_seed {
        s.noise_seed = n;
    }
    if let Some(b) = f.parcel_budget {
        s.parcel_budget = Some(b);
    }
    if let Some(m) = f.max_steps_per_parcel {
        s.max_steps_per_parcel = m;
    }
    if let Some(w) = f.waste {
        s.waste = match w {
            WasteName::Parcels => Waste::Parcels,
            WasteName::Volume => Waste::Volume,
        };
    }
    if let Some(sp) = f.spectrum {
        s.spectrum = spectrum_from_file(sp).map_err(bad)?;
    }
    if let Some(ph) = f.physics {
        set(&mut s.physics.g, ph.g);
        set(&mut s.physics.rho_a, ph.rho_a);
        set(&mut s.physics.rho_p, ph.rho_p);
        set(&mut s.physics.mu_f, ph.mu_f);
        if let Some(d) = ph.drag {
            s.physics.drag = match d {
                DragName::Chow => DragLaw::Chow,
                DragName::Sphere => DragLaw::Sphere,
            };
        }
    }
    if let Some(w) = f.wind {
        set(&mut s.wind.constant[0], w.x);
        set(&mut s.wind.constant[1], w.y);
        set(&mut s.wind.constant[2], w.z);
        if let Some(l) = w.log_law {
            s.wind.log_law = Some(LogLaw {
                u_star: l.u_star,
                z0: l.z0,
                direction: l.direction,
            });
        }
    }
    if let Some(h) = f.horizon {
        s.horizon = match h.kind {
            HorizonKind::Follow => Horizon::Follow {
                max_flight_time: h.max_flight_time.unwrap_or(60.0),
            },
            HorizonKind::Truncate => {
                if h.max_flight_time.is_some() {
                    return Err(bad(
                        "horizon.max_flight_time is not a setting of horizon kind \"truncate\""
                            .into(),
                    ));
                }
                Horizon::Truncate
            }
        };
    }
    if let Some(sc) = f.scheme {
        let only = |kind: &str, allowed: &[&str]| -> Result<(), CliError> {
            let given = [
                ("dt", sc.dt.is_some()),
                ("atol_pos", sc.atol_pos.is_some()),
                ("atol_vel", sc.atol_vel.is_some()),
                ("dt_init", sc.dt_init.is_some()),
                ("dt_max", sc.dt_max.is_some()),
            ];
            for (k, g) in given {
                if g && !allowed.contains(&k) {
                    return Err(bad(format!(
                        "scheme.{k} is not a setting of scheme kind \"{kind}\""
                    )));
                }
            }
            Ok(())
        };
        s.scheme = match sc.kind {
            SchemeKind::Euler | SchemeKind::Rk4 => {
                let name = if matches!(sc.kind, SchemeKind::Euler) {
                    "euler"
                } else {
                    "rk4"
                };
                only(name, &["dt"])?;
                let dt = sc
                    .dt
                    .ok_or_else(|| bad(format!("scheme kind \"{name}\" needs scheme.dt")))?;
                if matches!(sc.kind, SchemeKind::Euler) {
                    Scheme::Euler { dt }
                } else {
                    Scheme::Rk4 { dt }
                }
            }
            SchemeKind::Dp54 => {
                only("dp54", &["atol_pos", "atol_vel", "dt_init", "dt_max"])?;
                let Scheme::Dp54 {
                    atol_pos,
                    atol_vel,
                    dt_init,
                    dt_max,
                } = Scheme::<f64>::default_adaptive()
                else {
                    unreachable!("the default scheme is Dp54")
                };
                Scheme::Dp54 {
                    atol_pos: sc.atol_pos.unwrap_or(atol_pos),
                    atol_vel: sc.atol_vel.unwrap_or(atol_vel),
                    dt_init: sc.dt_init.unwrap_or(dt_init),
                    dt_max: sc.dt_max.unwrap_or(dt_max),
                }
            }
        };
    }
    let mut points = base.points;
    let mut geo = match f.reference {
        None => None,
        Some(r) => Some(GeoSource {
            reference: Geodetic::new(r.lat, r.lon, r.alt.unwrap_or(0.0))
                .map_err(|e| bad(format!("reference: {e}")))?,
            geojson: None,
        }),
    };
    if let Some(t) = f.targets {
        let kind = t.kind.unwrap_or(if t.geojson.is_some() {
            TargetKind::Geojson
        } else if t.points.is_some() || t.file.is_some() {
            TargetKind::Points
        } else {
            TargetKind::Disk
        });
        if !matches!(kind, TargetKind::Geojson) {
            let name = if matches!(kind, TargetKind::Disk) {
                "disk"
            } else {
                "points"
            };
            for (k, g) in [
                ("geojson", t.geojson.is_some()),
                ("spacing", t.spacing.is_some()),
            ] {
                if g {
                    return Err(bad(format!(
                        "targets.{k} is not a setting of targets kind \"{name}\""
                    )));
                }
            }
        }
        match kind {
            TargetKind::Geojson => {
                for (k, g) in [
                    ("count", t.count.is_some()),
                    ("centre", t.centre.is_some()),
                    ("radius", t.radius.is_some()),
                    ("seed", t.seed.is_some()),
                    ("points", t.points.is_some()),
                    ("file", t.file.is_some()),
                ] {
                    if g {
                        return Err(bad(format!(
                            "targets.{k} is not a setting of targets kind \"geojson\""
                        )));
                    }
                }
                let Some(file) = t.geojson else {
                    return Err(bad("targets kind \"geojson\" needs targets.geojson".into()));
                };
                let Some(g) = geo.as_mut() else {
                    return Err(bad(
                        "targets.geojson needs a [reference] point (lat, lon, alt) for its local frame"
                            .into(),
                    ));
                };
                let file = if file.is_relative() {
                    p.parent().unwrap_or(Path::new(".")).join(file)
                } else {
                    file
                };
                let file = std::path::absolute(&file).unwrap_or(file);
                let read = crate::geofield::read_geojson(&file, &g.reference, t.spacing)?;
                g.geojson = Some((file, t.spacing));
                s.targets.count = u32::try_from(read.points.len()).unwrap_or(u32::MAX);
                points = Some(read.points);
            }
            TargetKind::Disk => {
                if t.points.is_some() || t.file.is_some() {
                    return Err(bad(
                        "targets.points and targets.file are not settings of targets kind \"disk\""
                            .into(),
                    ));
                }
                if points.take().is_some() {
                    // From a base with target points to a disk: the base's own disk settings.
                    s.targets = base_disk.unwrap_or(s.targets);
                }
                let d = &mut s.targets;
                if let Some(c) = t.count {
                    d.count = c;
                }
                if let Some(c) = t.centre {
                    d.centre = c;
                }
                set(&mut d.radius, t.radius);
                if let Some(seed) = t.seed {
                    d.seed = seed;
                }
            }
            TargetKind::Points => {
                for (k, g) in [
                    ("count", t.count.is_some()),
                    ("centre", t.centre.is_some()),
                    ("radius", t.radius.is_some()),
                    ("seed", t.seed.is_some()),
                ] {
                    if g {
                        return Err(bad(format!(
                            "targets.{k} is not a setting of targets kind \"points\""
                        )));
                    }
                }
                let pts = match (t.points, t.file) {
                    (Some(pts), None) => pts,
                    (None, Some(file)) => {
                        let file = if file.is_relative() {
                            p.parent().unwrap_or(Path::new(".")).join(file)
                        } else {
                            file
                        };
                        read_points_csv(&file)?
                    }
                    (Some(_), Some(_)) => {
                        return Err(bad("give targets.points or targets.file, not both".into()));
                    }
                    (None, None) => {
                        return Err(bad(
                            "targets kind \"points\" needs targets.points or targets.file".into(),
                        ));
                    }
                };
                if pts.is_empty() {
                    return Err(bad("targets.points is empty".into()));
                }
                for (i, q) in pts.iter().enumerate() {
                    if !q[0].is_finite() || !q[1].is_finite() {
                        return Err(bad(format!("targets.points[{i}] is not finite")));
                    }
                }
                s.targets.count = pts.len() as u32;
                points = Some(pts);
            }
        }
    }
    s.validate().map_err(|e| core_error(&src, e))?;
    if s.targets.count == 0 {
        return Err(bad("targets.count must be greater than zero".into()));
    }
    Ok(HostScenario {
        source: src,
        base: base.base,
        scenario: s,
        points,
        geo,
    })
}

/// The `[aircraft]` section (MODEL.md 2) over the base's geometry `base`: `body` replaces the
/// body points (and the lines, which default to none with a new body), `lines` the lines,
/// `nozzle` the nozzles (`spray` defaults to true, `share` to 1). Checked here, each error
/// naming the key and the point's or nozzle's 0-based index.
fn geometry_from_file(a: AircraftFile, base: &Geometry<f64>) -> Result<Geometry<f64>, String> {
    let lines = match (&a.lines, &a.body) {
        (Some(l), _) => l.clone(),
        (None, Some(_)) => Vec::new(),
        (None, None) => base.lines().to_vec(),
    };
    let body = a.body.unwrap_or_else(|| base.body().to_vec());
    let nozzles: Vec<Nozzle<f64>> = match a.nozzle {
        None => base.nozzles().to_vec(),
        Some(list) => list
            .into_iter()
            .map(|z| Nozzle {
                root: z.root,
                tip: z.tip,
                spray: z.spray.unwrap_or(true),
                share: z.share.unwrap_or(1),
            })
            .collect(),
    };
    let g = Geometry::new(&body, &lines, &nozzles).map_err(|e| format!("aircraft: {e}"))?;
    let max = f64::from(cropdust_core::aircraft::MAX_OFFSET);
    for (i, p) in body.iter().enumerate() {
        if p.iter().any(|c| !c.is_finite()) {
            return Err(format!("aircraft.body[{i}] is not a finite number"));
        }
        if p.iter().any(|c| c.abs() > max) {
            return Err(format!(
                "aircraft.body[{i}] is out of range (offsets within {max} m of the centre)"
            ));
        }
    }
    for (i, l) in lines.iter().enumerate() {
        if l.iter().any(|&j| j as usize >= body.len()) {
            return Err(format!(
                "aircraft.lines[{i}] = [{}, {}] names a point beyond the {} body points",
                l[0],
                l[1],
                body.len()
            ));
        }
    }
    if nozzles.is_empty() {
        return Err("aircraft: at least one [[aircraft.nozzle]] is needed".into());
    }
    for (i, z) in nozzles.iter().enumerate() {
        z.validate().map_err(|e| {
            let key = match e {
                cropdust_core::Error::NonFinite(n)
                | cropdust_core::Error::NotPositive(n)
                | cropdust_core::Error::OutOfRange(n) => n.rsplit('.').next().unwrap_or(n),
                _ => "",
            };
            geometry_message(e, &format!("aircraft.nozzle[{i}].{key}"))
        })?;
    }
    if !nozzles.iter().any(|z| z.spray) {
        return Err("aircraft: no nozzle sprays (set spray = true on at least one)".into());
    }
    g.validate().map_err(|e| format!("aircraft: {e}"))?;
    Ok(g)
}

/// One line for a geometry error about `key`.
fn geometry_message(e: cropdust_core::Error, key: &str) -> String {
    use cropdust_core::Error as E;
    use cropdust_core::aircraft::{MAX_OFFSET, MIN_NOZZLE_LENGTH};
    match e {
        E::NonFinite(_) => format!("{key} is not a finite number"),
        E::NotPositive(_) => format!("{key} must be greater than zero"),
        E::OutOfRange("aircraft.nozzle.tip") | E::OutOfRange("aircraft.nozzle.root")
            if key.ends_with("tip") =>
        {
            format!(
                "{key} must be at least {MIN_NOZZLE_LENGTH} m from the root (coincident root and tip give no direction) and within {MAX_OFFSET} m of the centre"
            )
        }
        E::OutOfRange(_) => {
            format!("{key} is out of range (offsets within {MAX_OFFSET} m of the centre)")
        }
        other => format!("{key}: {other}"),
    }
}

/// The `[spectrum]` section (MODEL.md 10); an error names the key.
fn spectrum_from_file(sp: SpectrumFile) -> Result<Spectrum<f64>, String> {
    let not = |key: &str, kind: &str| {
        format!("spectrum.{key} is not a setting of spectrum kind \"{kind}\"")
    };
    match sp.kind {
        SpectrumKind::Mono => {
            for (k, g) in [
                ("gsd", sp.gsd.is_some()),
                ("classes", sp.classes.is_some()),
                ("scale_with_R", sp.scale_with_r.is_some()),
            ] {
                if g {
                    return Err(not(k, "mono"));
                }
            }
            Ok(Spectrum::Mono)
        }
        SpectrumKind::Lognormal => {
            if sp.classes.is_some() {
                return Err(not("classes", "lognormal"));
            }
            if sp.scale_with_r.is_some() {
                return Err(not("scale_with_R", "lognormal"));
            }
            let gsd = sp
                .gsd
                .ok_or_else(|| "spectrum kind \"lognormal\" needs spectrum.gsd".to_string())?;
            Ok(Spectrum::LogNormal { gsd })
        }
        SpectrumKind::Table => {
            if sp.gsd.is_some() {
                return Err(not("gsd", "table"));
            }
            let c = sp
                .classes
                .ok_or_else(|| "spectrum kind \"table\" needs spectrum.classes".to_string())?;
            let classes = Classes::new(&c).map_err(|e| format!("spectrum.classes: {e}"))?;
            Ok(Spectrum::Table {
                classes,
                scale_with_r: sp.scale_with_r.unwrap_or(false),
            })
        }
    }
}

/// Reads target points from CSV with columns `x_m`, `y_m` (or `x`, `y`); other columns (such as
/// `index`) are ignored. The output of `cropdust scenario targets` is such a file.
pub fn read_points_csv(p: &Path) -> Result<Vec<[f64; 2]>, CliError> {
    let text = read_text(p, "targets file")?;
    let src = p.display().to_string();
    let mut rd = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let headers = rd
        .headers()
        .map_err(|e| CliError::input(format!("targets file {src}: {e}")))?
        .clone();
    let col = |names: [&str; 2]| headers.iter().position(|h| names.contains(&h));
    let (Some(ix), Some(iy)) = (col(["x_m", "x"]), col(["y_m", "y"])) else {
        return Err(CliError::input(format!(
            "targets file {src}: needs columns x_m and y_m (or x and y)"
        )));
    };
    let mut out = Vec::new();
    for (row, rec) in rd.records().enumerate() {
        let rec = rec.map_err(|e| CliError::input(format!("targets file {src}: {e}")))?;
        let get = |i: usize, name: &str| -> Result<f64, CliError> {
            let v = rec.get(i).unwrap_or("");
            parse_finite(v).map_err(|m| {
                CliError::input(format!(
                    "targets file {src}: row {}: {name} = {v:?}: {m}",
                    row + 2
                ))
            })
        };
        out.push([get(ix, &headers[ix])?, get(iy, &headers[iy])?]);
    }
    Ok(out)
}

/// Parses a finite number, or says why not.
pub fn parse_finite(v: &str) -> Result<f64, String> {
    let x: f64 = v.trim().parse().map_err(|_| "not a number".to_string())?;
    if x.is_finite() {
        Ok(x)
    } else {
        Err("not a finite number".into())
    }
}

/// TOML for a scenario: every setting, with comments; `parse_scenario` reads it back to the same
/// scenario.
pub fn scenario_toml(h: &HostScenario) -> String {
    let s = &h.scenario;
    let f = |x: f64| format!("{x:?}");
    let mut o = String::new();
    o.push_str(&format!(
        "# cropdust scenario ({}). Units SI. Every key is optional: a missing key keeps\n\
         # the value of `base` (default \"seed\"). host/FORMATS.md describes every key.\n\n",
        h.source
    ));
    if h.base != "seed" {
        // Every key below is written out; the base carries the design bounds (and the plants
        // when the targets are left out).
        o.push_str(&format!(
            "# The built-in this scenario is based on: its design bounds apply.
base = \"{}\"\n\n",
            h.base
        ));
    }
    o.push_str("# Duration of the pass, s: the design bounds T_i <= T/4 <= T_f <= T, and the truncate horizon.\n");
    o.push_str(&format!("T = {}\n", f(s.t_total)));
    o.push_str("# Target radius R_t, m.\n");
    o.push_str(&format!("target_radius = {}\n", f(s.target_radius)));
    o.push_str("# Splatter: a parcel of radius R hits targets within beta R + R_t.\n");
    o.push_str(&format!("beta = {}\n", f(s.beta)));
    o.push_str("# Cost Pi = w1 (1 - T_h/T_tot) + w2 (1 - P_h/P_tot).\n");
    o.push_str(&format!("w1 = {}\nw2 = {}\n", f(s.w1), f(s.w2)));
    o.push_str(
        "# Spray noise: \"isotropic\" (uniform on the sphere) or \"octant\" (the seed script).\n",
    );
    o.push_str(&format!(
        "noise = \"{}\"\n",
        match s.noise {
            Noise::Isotropic => "isotropic",
            Noise::Octant => "octant",
        }
    ));
    if let Some(n) = s.geometry.seed_preset() {
        o.push_str("# The seed's aircraft (MODEL.md 2), spraying from \"centre\" or \"all\" its nozzles (parcel k\n# leaves nozzle k mod 3: left, centre, right); an [aircraft] table gives any other geometry.\n");
        o.push_str(&format!(
            "nozzles = \"{}\"\n",
            match n {
                Nozzles::Centre => "centre",
                Nozzles::All => "all",
            }
        ));
    }
    o.push_str("# true: the velocity turns with the body (turns are arcs); false: constant (0, v_plane, 0).\n");
    o.push_str(&format!("coordinated = {}\n", s.coordinated));
    o.push_str("# Seed of the spray-noise stream that every design shares.\n");
    o.push_str(&format!("noise_seed = {}\n", s.noise_seed));
    o.push_str("# At most this many computational parcels per evaluation, each standing for N/budget\n# physical parcels; leave out for one per physical parcel.\n");
    match s.parcel_budget {
        Some(b) => o.push_str(&format!("parcel_budget = {b}\n")),
        None => o.push_str("# parcel_budget = 2000\n"),
    }
    o.push_str(
        "# Integration steps after which a parcel is abandoned (step-limited, hits nothing).\n",
    );
    o.push_str(&format!(
        "max_steps_per_parcel = {}\n",
        s.max_steps_per_parcel
    ));
    o.push_str("# Cost's waste term: \"parcels\" (1 - P_h/P_tot, the seed) or \"volume\" (1 - V_hit/V_released).\n");
    o.push_str(&format!(
        "waste = \"{}\"\n",
        match s.waste {
            Waste::Parcels => "parcels",
            Waste::Volume => "volume",
        }
    ));
    if s.geometry.seed_preset().is_none() {
        aircraft_toml(&mut o, &s.geometry);
    }
    let p = &s.physics;
    o.push_str("\n[physics]\n# Gravity m/s^2 (along -z), air and parcel density kg/m^3, air viscosity Pa s.\n");
    o.push_str(&format!(
        "g = {}\nrho_a = {}\nrho_p = {}\nmu_f = {}\n",
        f(p.g),
        f(p.rho_a),
        f(p.rho_p),
        f(p.mu_f)
    ));
    o.push_str("# Drag law: \"chow\" (MODEL.md 1, the seed's) or \"sphere\" (the standard sphere curve for\n# spray droplets, MODEL.md 12; neither models drops above ~1.5 mm flattening).\n");
    o.push_str(&format!("drag = \"{}\"\n", p.drag.name()));
    let w = &s.wind;
    o.push_str("\n[wind]\n# Constant wind vector, m/s.\n");
    o.push_str(&format!(
        "x = {}\ny = {}\nz = {}\n",
        f(w.constant[0]),
        f(w.constant[1]),
        f(w.constant[2])
    ));
    match &w.log_law {
        Some(l) => {
            o.push_str("# Neutral log-law boundary layer added to the constant wind:\n# |v| = u_star / 0.41 ln(max(z, z0) / z0) towards `direction` (radians from +x towards +y).\n");
            o.push_str(&format!(
                "[wind.log_law]\nu_star = {}\nz0 = {}\ndirection = {}\n",
                f(l.u_star),
                f(l.z0),
                f(l.direction)
            ));
        }
        None => o.push_str("# Optional log-law boundary layer, e.g.:\n# [wind.log_law]\n# u_star = 0.3\n# z0 = 0.02\n# direction = 0.0\n"),
    }
    if let Some(g) = &h.geo {
        let r = &g.reference;
        o.push_str("\n[reference]\n# The local frame's origin (MODEL.md 11): WGS84 latitude and longitude, degrees,\n# altitude above the ellipsoid, m. Geodetic positions convert to x east, y north about it.\n");
        o.push_str(&format!(
            "lat = {}\nlon = {}\nalt = {}\n",
            f(r.lat),
            f(r.lon),
            f(r.alt)
        ));
    }
    o.push_str("\n[targets]\n");
    let geojson = h.geo.as_ref().and_then(|g| g.geojson.as_ref());
    match (&h.points, geojson) {
        (Some(_), Some((file, spacing))) => {
            o.push_str("# kind = \"geojson\": points, and polygons filled on a grid of `spacing` m, from a GeoJSON\n# file (longitude, latitude), about [reference].\n");
            o.push_str("kind = \"geojson\"\n");
            o.push_str(&format!(
                "geojson = {}\n",
                toml::Value::String(file.display().to_string())
            ));
            if let Some(sp) = spacing {
                o.push_str(&format!("spacing = {}\n", f(*sp)));
            }
        }
        (None, _) => {
            let t = &s.targets;
            o.push_str("# kind = \"disk\": `count` targets uniform in a disk, drawn from `seed`;\n# kind = \"points\": give `points = [[x, y], ...]` or `file = \"targets.csv\"` instead.\n");
            o.push_str(&format!(
                "kind = \"disk\"\ncount = {}\ncentre = [{}, {}]\nradius = {}\nseed = {}\n",
                t.count,
                f(t.centre[0]),
                f(t.centre[1]),
                f(t.radius),
                t.seed
            ));
        }
        (Some(pts), None) => {
            o.push_str("kind = \"points\"\npoints = [\n");
            for q in pts {
                o.push_str(&format!("  [{}, {}],\n", f(q[0]), f(q[1])));
            }
            o.push_str("]\n");
        }
    }
    o.push_str("\n[horizon]\n# \"follow\": until landing; airborne after max_flight_time s is lost.\n# \"truncate\": the seed script; stop at T, airborne parcels scored at their ground projection.\n");
    match s.horizon {
        Horizon::Follow { max_flight_time } => o.push_str(&format!(
            "kind = \"follow\"\nmax_flight_time = {}\n",
            f(max_flight_time)
        )),
        Horizon::Truncate => o.push_str("kind = \"truncate\"\n"),
    }
    o.push_str("\n[scheme]\n# \"dp54\" (adaptive: atol_pos m, atol_vel m/s, dt_init s, dt_max s), or \"rk4\" / \"euler\" with a fixed dt s.\n");
    match s.scheme {
        Scheme::Euler { dt } => o.push_str(&format!("kind = \"euler\"\ndt = {}\n", f(dt))),
        Scheme::Rk4 { dt } => o.push_str(&format!("kind = \"rk4\"\ndt = {}\n", f(dt))),
        Scheme::Dp54 {
            atol_pos,
            atol_vel,
            dt_init,
            dt_max,
        } => o.push_str(&format!(
            "kind = \"dp54\"\natol_pos = {}\natol_vel = {}\ndt_init = {}\ndt_max = {}\n",
            f(atol_pos),
            f(atol_vel),
            f(dt_init),
            f(dt_max)
        )),
    }
    o.push_str("\n[spectrum]\n# Parcel radii (MODEL.md 10): \"mono\" (every parcel R), \"lognormal\" (gsd > 1; R the volume\n# median radius), or \"table\" (classes = [[radius m, volume fraction], ...] by increasing radius,\n# fractions summing to 1; scale_with_R = true scales the table's volume median to R).\n");
    match &s.spectrum {
        Spectrum::Mono => o.push_str("kind = \"mono\"\n"),
        Spectrum::LogNormal { gsd } => {
            o.push_str(&format!("kind = \"lognormal\"\ngsd = {}\n", f(*gsd)))
        }
        Spectrum::Table {
            classes,
            scale_with_r,
        } => {
            o.push_str("kind = \"table\"\nclasses = [\n");
            for [r, v] in classes.iter() {
                o.push_str(&format!("  [{}, {}],\n", f(r), f(v)));
            }
            o.push_str(&format!("]\nscale_with_R = {scale_with_r}\n"));
        }
    }
    o
}

/// The `[aircraft]` table of `g` (MODEL.md 2).
fn aircraft_toml(o: &mut String, g: &Geometry<f64>) {
    let f = |x: f64| format!("{x:?}");
    let v = |p: &[f64; 3]| format!("[{}, {}, {}]", f(p[0]), f(p[1]), f(p[2]));
    o.push_str("\n[aircraft]\n# The aircraft's geometry (MODEL.md 2): offsets from the centre at time 0, m (x right,\n# y along the nose, z up), turning with the body. Body points and lines (0-based point pairs)\n# are drawn in pictures; the nozzles spray.\n");
    o.push_str("body = [\n");
    for p in g.body() {
        o.push_str(&format!("  {},\n", v(p)));
    }
    o.push_str("]\nlines = [");
    let lines: Vec<String> = g
        .lines()
        .iter()
        .map(|l| format!("[{}, {}]", l[0], l[1]))
        .collect();
    o.push_str(&lines.join(", "));
    o.push_str("]\n");
    o.push_str("# Nozzles: parcels leave the tip along unit(tip - root) (plus the spray noise); the spraying\n# nozzles share the flow in integer parts `share` (nozzle i releases share_i of every sum(share)\n# parcels, by smooth weighted round robin; equal shares: parcel k from the (k mod n)-th).\n");
    for z in g.nozzles() {
        o.push_str(&format!(
            "[[aircraft.nozzle]]\nroot = {}\ntip = {}\nspray = {}\nshare = {}\n",
            v(&z.root),
            v(&z.tip),
            z.spray,
            z.share
        ));
    }
}

/// Scenario selection, shared by every subcommand (`#[command(flatten)]`).
#[derive(clap::Args, Clone, Debug, Default)]
pub struct ScenarioArgs {
    /// Scenario: a built-in name (seed, script, drone) or a TOML file (host/FORMATS.md). Default: seed.
    #[arg(long, value_name = "NAME|FILE")]
    pub scenario: Option<PathBuf>,
}

impl ScenarioArgs {
    /// Loads the selected scenario, with explicit target points if the file gives them.
    pub fn load(&self) -> Result<HostScenario, CliError> {
        load_host_scenario(self.scenario.as_deref())
    }
}

/// Design selection, shared by every subcommand that takes one design (`#[command(flatten)]`).
#[derive(clap::Args, Clone, Debug, Default)]
pub struct DesignArgs {
    /// Design file, JSON or TOML (by extension): the 13 variables by name (host/FORMATS.md).
    /// Without it the design starts from the centre of the seed bounds.
    #[arg(long, value_name = "FILE")]
    pub design: Option<PathBuf>,
    /// Override one design variable, e.g. `--set R=0.1 --set omega_z=0.3` (names: v_plane,
    /// omega_x, omega_y, omega_z, r_x, r_y, r_z, R, A, T_i, T_f, zeta, v_drop).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
}

/// Index of a design variable by name, or an error listing the valid names.
pub fn var_index(name: &str, ctx: &str) -> Result<usize, CliError> {
    VAR_NAMES.iter().position(|n| *n == name).ok_or_else(|| {
        CliError::input(format!(
            "{ctx}: unknown design variable {name:?} (expected one of: {})",
            VAR_NAMES.join(", ")
        ))
    })
}

/// Parses one `--set name=value`.
pub fn parse_set(s: &str) -> Result<(usize, f64), CliError> {
    let ctx = format!("--set {s}");
    let (name, value) = s
        .split_once('=')
        .ok_or_else(|| CliError::input(format!("{ctx}: expected NAME=VALUE")))?;
    let i = var_index(name.trim(), &ctx)?;
    let x = parse_finite(value)
        .map_err(|m| CliError::input(format!("{ctx}: {:?} is {m}", value.trim())))?;
    Ok((i, x))
}

/// Values of a design file, by variable, with the file's own errors.
fn design_values(p: &Path) -> Result<[Option<f64>; NVARS], CliError> {
    let text = read_text(p, "design file")?;
    let src = p.display().to_string();
    let is_toml = p
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("toml"));
    let map: BTreeMap<String, serde_json::Value> = if is_toml {
        let t: toml::Table = toml::from_str(&text).map_err(|e| toml_error(p, &text, &e))?;
        let mut m = BTreeMap::new();
        for (k, v) in t {
            let j = match v {
                toml::Value::Float(x) if !x.is_finite() => {
                    return Err(CliError::input(format!(
                        "design file {src}: {k} = {x}: not a finite number"
                    )));
                }
                toml::Value::Float(x) => serde_json::json!(x),
                toml::Value::Integer(i) => serde_json::json!(i as f64),
                toml::Value::String(s) => serde_json::Value::String(s),
                toml::Value::Table(t) => serde_json::to_value(t)
                    .map_err(|e| CliError::input(format!("design file {src}: {k}: {e}")))?,
                other => serde_json::Value::String(other.to_string()),
            };
            m.insert(k, j);
        }
        m
    } else {
        serde_json::from_str(&text)
            .map_err(|e| CliError::input(format!("design file {src}: {e}")))?
    };
    parse_design_map(&map, &format!("design file {src}"))
}

/// The variables of one design object (keys = [`VAR_NAMES`]). An object with a `design` key
/// (such as the JSON that `cropdust simulate --json` writes) is read from that key, and its other
/// keys are ignored.
pub fn parse_design_map(
    map: &BTreeMap<String, serde_json::Value>,
    ctx: &str,
) -> Result<[Option<f64>; NVARS], CliError> {
    if let Some(serde_json::Value::Object(inner)) = map.get("design") {
        let m: BTreeMap<String, serde_json::Value> =
            inner.iter().map(|(k, v)| (k.clone(), v.clone())).collect();
        return parse_design_map(&m, ctx);
    }
    let mut out = [None; NVARS];
    for (k, v) in map {
        let i = var_index(k, ctx)?;
        let x = match v {
            serde_json::Value::Number(n) => n.as_f64(),
            serde_json::Value::String(s) => {
                return Err(CliError::input(format!(
                    "{ctx}: {k} = {s}: {}",
                    parse_finite(s)
                        .err()
                        .unwrap_or_else(|| "must be a number, not a string".into())
                )));
            }
            _ => None,
        };
        let x = x.ok_or_else(|| CliError::input(format!("{ctx}: {k} = {v}: not a number")))?;
        if !x.is_finite() {
            return Err(CliError::input(format!(
                "{ctx}: {k} = {x}: not a finite number"
            )));
        }
        out[i] = Some(x);
    }
    Ok(out)
}

/// Checks a complete design the way the CLI wants it: the core's validation (finite, R > 0, ...)
/// and a release window `T_f > T_i`.
pub fn check_design(d: &Design<f64>, ctx: &str) -> Result<(), CliError> {
    d.validate()
        .map_err(|e| CliError::input(format!("{ctx}: {e}")))?;
    if d.t_f <= d.t_i {
        return Err(CliError::input(format!(
            "{ctx}: T_f = {} must be greater than T_i = {} (empty release window)",
            d.t_f, d.t_i
        )));
    }
    Ok(())
}

impl DesignArgs {
    /// The design and a description of where it came from; without a file the design starts
    /// from the centre of the seed bounds.
    pub fn load(&self, scenario: &Scenario<f64>) -> Result<(Design<f64>, String), CliError> {
        let start = Design::seed_midpoint(scenario.t_total).to_array();
        self.load_from(start, "centre of the seed bounds")
    }

    /// [`Self::load`] for a host scenario: without a file the design starts from the centre of
    /// the scenario's own bounds ([`scenario_bounds`]: the drone's for `drone`).
    pub fn load_host(&self, h: &HostScenario) -> Result<(Design<f64>, String), CliError> {
        if h.base != "drone" {
            return self.load(&h.scenario);
        }
        let start = scenario_bounds(h).map(|(lo, hi)| 0.5 * (lo + hi));
        self.load_from(start, "centre of the drone bounds")
    }

    fn load_from(
        &self,
        start: [f64; NVARS],
        start_name: &str,
    ) -> Result<(Design<f64>, String), CliError> {
        let (mut vals, mut source, file_given) = match &self.design {
            Some(p) => (design_values(p)?, p.display().to_string(), true),
            None => (start.map(Some), start_name.to_string(), false),
        };
        for s in &self.set {
            let (i, x) = parse_set(s)?;
            vals[i] = Some(x);
        }
        if !self.set.is_empty() {
            source.push_str(&format!(" with --set {}", self.set.join(" --set ")));
        }
        let mut a = [0.0; NVARS];
        for i in 0..NVARS {
            a[i] = vals[i].ok_or_else(|| {
                CliError::input(format!(
                    "design{}: {} is missing (give it in the file or with --set {}=VALUE)",
                    if file_given {
                        format!(
                            " file {}",
                            self.design
                                .as_ref()
                                .map(|p| p.display().to_string())
                                .unwrap_or_default()
                        )
                    } else {
                        String::new()
                    },
                    VAR_NAMES[i],
                    VAR_NAMES[i]
                ))
            })?;
        }
        let d = Design::from_array(a);
        check_design(&d, &format!("design ({source})"))?;
        Ok((d, source))
    }
}

/// A design as a JSON object keyed by variable name.
pub fn design_json(d: &Design<f64>) -> serde_json::Value {
    let a = d.to_array();
    let mut m = serde_json::Map::new();
    for i in 0..NVARS {
        m.insert(VAR_NAMES[i].into(), serde_json::json!(a[i]));
    }
    serde_json::Value::Object(m)
}

/// The variables of a design outside the scenario's bounds ([`scenario_bounds`]), for a note
/// in reports.
pub fn outside_bounds(d: &Design<f64>, h: &HostScenario) -> Vec<&'static str> {
    let a = d.to_array();
    scenario_bounds(h)
        .iter()
        .enumerate()
        .filter(|(i, (lo, hi))| a[*i] < *lo || a[*i] > *hi)
        .map(|(i, _)| VAR_NAMES[i])
        .collect()
}

/// The disk field of a scenario or its explicit points, in `f64` (the reference's field).
pub fn target_points_f64(h: &HostScenario) -> Vec<[f64; 2]> {
    match &h.points {
        Some(p) => p.clone(),
        None => crate::reference::disk_targets(&h.scenario.targets),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use cropdust_core::scenario::DiskTargets;

    fn parse(text: &str) -> Result<HostScenario, CliError> {
        parse_scenario(text, Path::new("test.toml"))
    }

    #[test]
    fn builtins_round_trip() {
        for (name, _) in BUILTIN {
            let h = load_host_scenario(Some(Path::new(name))).unwrap();
            let text = scenario_toml(&h);
            let back = parse(&text).unwrap();
            assert_eq!(back.scenario, h.scenario, "{name}:\n{text}");
            assert_eq!(back.points, h.points, "{name}");
        }
    }

    /// The built-in drone (MODEL.md 8): its settings, its plant grid and its bounds.
    #[test]
    fn drone_is_the_model_drone() {
        let h = load_host_scenario(Some(Path::new("drone"))).unwrap();
        let s = &h.scenario;
        s.validate().unwrap();
        assert_eq!(s.physics.drag, DragLaw::Sphere);
        assert_eq!(s.spectrum, Spectrum::LogNormal { gsd: 1.5 });
        assert_eq!(s.t_total, 5.0);
        assert_eq!(s.wind.constant, [0.0; 3]);
        let l = s.wind.log_law.unwrap();
        assert_eq!((l.u_star, l.z0, l.direction), (0.3, 0.05, 0.0));
        assert_eq!((s.target_radius, s.beta), (0.15, 40.0));
        assert_eq!(s.parcel_budget, Some(4000));
        let p = h.points.as_ref().unwrap();
        assert_eq!((p.len(), s.targets.count), (17 * 61, 17 * 61));
        assert!(p.contains(&[-6.0, 0.0]) && p.contains(&[6.0, 30.0]) && p.contains(&[0.75, 0.5]));
        let b = scenario_bounds(&h);
        assert_eq!(b[7], (50.0e-6, 250.0e-6));
        assert_eq!((b[9], b[10]), ((0.0, 1.25), (1.25, 5.0)));
        // Every corner of the bounds is a valid design, and the default start is their centre.
        Design::from_array(b.map(|x| x.0)).validate().unwrap();
        Design::from_array(b.map(|x| x.1)).validate().unwrap();
        let (d, src) = DesignArgs::default().load_host(&h).unwrap();
        assert!((d.radius / 150.0e-6 - 1.0).abs() < 1e-12, "{}", d.radius);
        assert!(src.contains("drone bounds"), "{src}");
        assert!(outside_bounds(&d, &h).is_empty());
        // The seed keeps the seed bounds.
        let seed = load_host_scenario(None).unwrap();
        assert_eq!(scenario_bounds(&seed), Scenario::<f64>::seed().bounds());
        // A boom of 4 nozzles across 2 m below the rotors, all spraying, equal shares.
        let z = s.geometry.nozzles();
        assert_eq!(z.len(), 4);
        assert!(
            z.iter()
                .all(|n| n.spray && n.share == 1 && n.direction() == [0.0, 0.0, -1.0])
        );
        assert_eq!(z[3].tip[0] - z[0].tip[0], 1.5);
        assert!(z.iter().all(|n| n.root[2] < 0.0 && n.root[0].abs() < 1.0));
        assert_eq!(s.geometry.seed_preset(), None);
        let a = s.geometry.assignment();
        assert_eq!(
            (0..8).map(|j| a.nozzle(j)).collect::<Vec<_>>(),
            [0, 1, 2, 3, 0, 1, 2, 3]
        );
    }

    #[test]
    fn aircraft_table_round_trips_and_old_nozzles_keep_working() {
        let text = "[aircraft]\nbody = [[0.0, 1.0, 0.0], [0.0, -1.0, 0.0]]\nlines = [[0, 1]]\n\
            [[aircraft.nozzle]]\nroot = [-1.0, 0.0, -0.2]\ntip = [-1.1, 0.0, -0.3]\nshare = 2\n\
            [[aircraft.nozzle]]\nroot = [0.0, 0.0, -0.2]\ntip = [0.0, 0.0, -0.3]\nspray = false\n\
            [[aircraft.nozzle]]\nroot = [1.0, 0.0, -0.2]\ntip = [1.0, 0.1, -0.3]\n";
        let h = parse(text).unwrap();
        let g = &h.scenario.geometry;
        assert_eq!(g.body(), [[0.0, 1.0, 0.0], [0.0, -1.0, 0.0]]);
        assert_eq!(g.lines(), [[0, 1]]);
        let z = g.nozzles();
        assert_eq!(z.len(), 3);
        assert_eq!(
            (z[0].share, z[0].spray, z[1].spray, z[2].share),
            (2, true, false, 1)
        );
        assert_eq!(z[2].tip, [1.0, 0.1, -0.3]);
        let shown = scenario_toml(&h);
        assert!(
            shown.contains("[[aircraft.nozzle]]") && !shown.contains("nozzles ="),
            "{shown}"
        );
        assert_eq!(parse(&shown).unwrap().scenario, h.scenario);
        // Only the nozzles: the base's body and lines stay.
        let h =
            parse("[[aircraft.nozzle]]\nroot = [0.0, 0.0, 0.0]\ntip = [0.0, 0.0, -1.0]\n").unwrap();
        let g = h.scenario.geometry;
        assert_eq!(g.body(), Geometry::<f64>::seed(Nozzles::Centre).body());
        assert_eq!(g.lines().len(), 7);
        // The older option is the seed's aircraft with its presets, shown as before.
        for (v, n) in [("centre", Nozzles::Centre), ("all", Nozzles::All)] {
            let h = parse(&format!("nozzles = \"{v}\"\n")).unwrap();
            assert_eq!(h.scenario.geometry, Geometry::seed(n));
            let shown = scenario_toml(&h);
            assert!(shown.contains(&format!("nozzles = \"{v}\"")));
            assert!(!shown.contains("\n[aircraft]\n"));
        }
        let h = parse("base = \"drone\"\nnozzles = \"all\"\n").unwrap();
        assert_eq!(h.scenario.geometry, Geometry::seed(Nozzles::All));
    }

    #[test]
    fn bad_aircraft_tables_are_named() {
        let err = |text: &str| parse(text).unwrap_err().to_string();
        let nz = |extra: &str| {
            format!(
                "[[aircraft.nozzle]]\nroot = [0.0, 0.0, 0.0]\ntip = [0.0, 0.0, -1.0]\n\
                 [[aircraft.nozzle]]\n{extra}\n"
            )
        };
        let cases = [
            (
                nz("root = [1.0, 0.0, 0.0]\ntip = [1.0, 0.0, 0.0]"),
                "aircraft.nozzle[1].tip must be at least 0.001 m from the root",
            ),
            (
                nz("root = [1.0, 0.0, 0.0]\ntip = [1.0, 0.0, -1.0]\nshare = 0"),
                "aircraft.nozzle[1].share must be greater than zero",
            ),
            (
                nz("root = [1.0, 0.0, nan]\ntip = [1.0, 0.0, -1.0]"),
                "aircraft.nozzle[1].root is not a finite number",
            ),
            (
                nz("root = [1.0, 0.0, 0.0]\ntip = [1e9, 0.0, -1.0]"),
                "aircraft.nozzle[1].tip",
            ),
            (
                "[aircraft]\nnozzle = []\n".to_string(),
                "aircraft: at least one [[aircraft.nozzle]] is needed",
            ),
            (
                "[[aircraft.nozzle]]\nroot = [0.0, 0.0, 0.0]\ntip = [0.0, 0.0, -1.0]\nspray = false\n"
                    .to_string(),
                "aircraft: no nozzle sprays",
            ),
            (
                "[aircraft]\nbody = [[0.0, 0.0, 0.0]]\nlines = [[0, 1]]\n".to_string(),
                "aircraft.lines[0] = [0, 1] names a point beyond the 1 body points",
            ),
            (
                "[aircraft]\nbody = [[0.0, inf, 0.0]]\n".to_string(),
                "aircraft.body[0] is not a finite number",
            ),
            (
                format!("[aircraft]\nbody = [{}]\n", vec!["[0.0, 0.0, 0.0]"; 13].join(", ")),
                "aircraft: 13 body points exceed the capacity of 12",
            ),
            (
                "[aircraft]\n".to_string()
                    + &"[[aircraft.nozzle]]\nroot = [0.0, 0.0, 0.0]\ntip = [0.0, 0.0, -1.0]\n"
                        .repeat(9),
                "aircraft: 9 nozzles exceed the capacity of 8",
            ),
            (
                nz("root = [1.0, 0.0, 0.0]\ntip = [1.0, 0.0, -1.0]\nshare = 256"),
                "aircraft: 257 nozzle shares exceed the capacity of 256",
            ),
            (
                "nozzles = \"all\"\n[aircraft]\nlines = []\n".to_string(),
                "give nozzles (the seed aircraft's presets) or [aircraft], not both",
            ),
            (
                nz("root = [1.0, 0.0, 0.0]\ntip = [1.0, 0.0, -1.0]\nshare = 0.5"),
                "share",
            ),
            (
                nz("root = [1.0, 0.0, 0.0]\ntip = [1.0, 0.0, -1.0]\nangle = 3"),
                "angle",
            ),
        ];
        for (text, want) in cases {
            let e = err(&text);
            assert!(e.contains(want), "{text}\n-> {e}\n(want {want:?})");
            assert!(e.starts_with("test.toml"), "{e}");
            assert!(!e.contains('\n'), "{e}");
        }
    }

    #[test]
    fn every_field_round_trips() {
        let mut s = Scenario::<f64>::seed();
        s.physics.g = 9.7;
        s.physics.drag = DragLaw::Sphere;
        s.wind.constant = [1.5, -2.0, 0.25];
        s.wind.log_law = Some(LogLaw {
            u_star: 0.3,
            z0: 0.02,
            direction: 1.0,
        });
        s.targets = DiskTargets {
            count: 17,
            centre: [3.0, -4.0],
            radius: 12.5,
            seed: 99,
        };
        s.target_radius = 0.5;
        s.beta = 10.0;
        s.w1 = 0.7;
        s.w2 = 1.3;
        s.t_total = 3.0;
        s.noise = Noise::Octant;
        s.geometry = Geometry::seed(Nozzles::All);
        s.coordinated = true;
        s.horizon = Horizon::Follow {
            max_flight_time: 30.0,
        };
        s.scheme = Scheme::Rk4 { dt: 1e-3 };
        s.noise_seed = 12345;
        s.parcel_budget = Some(500);
        s.max_steps_per_parcel = 777;
        let h = HostScenario {
            source: "t".into(),
            base: "seed".into(),
            scenario: s,
            points: None,
            geo: None,
        };
        let back = parse(&scenario_toml(&h)).unwrap();
        assert_eq!(back.scenario, s);
        for (sp, waste) in [
            (Spectrum::LogNormal { gsd: 1.5 }, Waste::Volume),
            (
                Spectrum::Table {
                    classes: Classes::new(&[[5e-5, 0.25], [1e-4, 0.5], [2e-4, 0.25]]).unwrap(),
                    scale_with_r: true,
                },
                Waste::Parcels,
            ),
        ] {
            let mut sc = s;
            sc.spectrum = sp;
            sc.waste = waste;
            let h = HostScenario {
                source: "t".into(),
                base: "seed".into(),
                scenario: sc,
                points: None,
                geo: None,
            };
            assert_eq!(parse(&scenario_toml(&h)).unwrap().scenario, sc);
        }
        let mut listed = s;
        listed.horizon = Horizon::Truncate;
        listed.scheme = Scheme::Euler { dt: 2e-4 };
        let h = HostScenario {
            points: Some(vec![[1.0, 2.0], [3.5, -4.25]]),
            scenario: listed,
            source: "t".into(),
            base: "seed".into(),
            geo: None,
        };
        let back = parse(&scenario_toml(&h)).unwrap();
        assert_eq!(back.points, h.points);
        // The disk settings do not apply to an explicit list (only its count is kept).
        assert_eq!(back.scenario.targets.count, 2);
        let mut expected = h.scenario;
        expected.targets = back.scenario.targets;
        assert_eq!(back.scenario, expected);
    }

    #[test]
    fn errors_name_the_key() {
        let e = parse("bta = 3.0\n").unwrap_err().to_string();
        assert!(
            e.contains("test.toml") && e.contains("bta") && e.contains("line 1"),
            "{e}"
        );
        let e = parse("[physics]\nmu_f = -1.0\n").unwrap_err().to_string();
        assert!(e.contains("physics.mu_f must be greater than zero"), "{e}");
        let e = parse("beta = nan\n").unwrap_err().to_string();
        assert!(e.contains("beta is not a finite number"), "{e}");
        let e = parse("[wind.log_law]\nu_star = 0.3\nz0 = 0.0\ndirection = 0.0\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("wind.log_law.z0"), "{e}");
        let e = parse("[scheme]\nkind = \"rk4\"\n").unwrap_err().to_string();
        assert!(e.contains("needs scheme.dt"), "{e}");
        let e = parse("[scheme]\nkind = \"dp54\"\ndt = 0.1\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("scheme.dt is not a setting"), "{e}");
        let e = parse("[physics]\ndrag = \"stokes\"\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("stokes") && e.contains("sphere"), "{e}");
        for (text, key) in [
            (
                "[spectrum]\nkind = \"lognormal\"\ngsd = 1.0\n",
                "spectrum.gsd",
            ),
            ("[spectrum]\nkind = \"lognormal\"\n", "spectrum.gsd"),
            ("[spectrum]\nkind = \"mono\"\ngsd = 1.5\n", "spectrum.gsd"),
            (
                "[spectrum]\nkind = \"table\"\nclasses = []\n",
                "spectrum.classes",
            ),
            (
                "[spectrum]\nkind = \"table\"\nclasses = [[1e-4, 0.5]]\n",
                "spectrum.classes",
            ),
            (
                "[spectrum]\nkind = \"table\"\nclasses = [[-1e-4, 1.0]]\n",
                "spectrum.classes radius",
            ),
            ("waste = \"mass\"\n", "waste"),
        ] {
            let e = parse(text).unwrap_err().to_string();
            assert!(e.contains(key), "{text}: {e}");
        }
        let e = parse("noise = \"gaussian\"\n").unwrap_err().to_string();
        assert!(e.contains("gaussian") && e.contains("isotropic"), "{e}");
        let e = parse("[targets]\nkind = \"points\"\npoints = []\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("empty"), "{e}");
        assert!(!e.contains('\n'));
    }

    #[test]
    fn partial_file_keeps_base() {
        let h = parse("base = \"script\"\nbeta = 10\n").unwrap();
        assert_eq!(h.scenario.beta, 10.0);
        assert_eq!(h.scenario.horizon, Horizon::Truncate);
        assert_eq!(h.scenario.noise, Noise::Octant);
    }

    /// A file based on the drone keeps the drone's plants and design bounds unless it sets its
    /// own targets; switching to a disk gives the base's disk settings, not the plant count.
    #[test]
    fn drone_based_file_keeps_plants_and_bounds() {
        let drone = builtin_host("drone").unwrap();
        let h = parse("base = \"drone\"\nbeta = 20\n").unwrap();
        assert_eq!(h.base, "drone");
        assert_eq!(h.points, drone.points);
        assert_eq!(h.scenario.targets, drone.scenario.targets);
        assert_eq!(scenario_bounds(&h), drone_bounds(drone.scenario.t_total));
        let (start, _) = DesignArgs::default().load_host(&h).unwrap();
        assert_eq!(start, DesignArgs::default().load_host(&drone).unwrap().0);
        let shown = parse(&scenario_toml(&drone)).unwrap();
        assert_eq!(
            (shown.base.as_str(), &shown.points),
            ("drone", &drone.points)
        );
        assert_eq!(shown.scenario, drone.scenario);
        let d = parse("base = \"drone\"\n[targets]\nkind = \"disk\"\n").unwrap();
        assert_eq!(d.points, None);
        assert_eq!(d.scenario.targets, builtin("drone").unwrap().targets);
        let p = parse("base = \"drone\"\n[targets]\npoints = [[1.0, 2.0]]\n").unwrap();
        assert_eq!(p.points, Some(vec![[1.0, 2.0]]));
        let s = parse("beta = 20\n").unwrap();
        assert_eq!((s.base.as_str(), &s.points), ("seed", &None));
        assert_eq!(scenario_bounds(&s), Scenario::<f64>::seed().bounds());
    }

    #[test]
    fn set_overrides() {
        assert_eq!(parse_set("R=0.1").unwrap(), (7, 0.1));
        assert!(
            parse_set("Q=1")
                .unwrap_err()
                .to_string()
                .contains("unknown design variable")
        );
        assert!(
            parse_set("R=nan")
                .unwrap_err()
                .to_string()
                .contains("finite")
        );
        assert!(
            parse_set("R")
                .unwrap_err()
                .to_string()
                .contains("NAME=VALUE")
        );
        let a = DesignArgs {
            design: None,
            set: vec!["T_i=0.6".into(), "T_f=0.5".into()],
        };
        let e = a.load(&Scenario::seed()).unwrap_err().to_string();
        assert!(
            e.contains("T_f = 0.5 must be greater than T_i = 0.6"),
            "{e}"
        );
    }

    #[test]
    fn design_map_from_output_json() {
        let d = Design::<f64>::seed_midpoint(2.5);
        let j = serde_json::json!({"design": design_json(&d), "pi": 1.0});
        let m: BTreeMap<String, serde_json::Value> = serde_json::from_value(j).unwrap();
        let v = parse_design_map(&m, "x").unwrap();
        assert_eq!(v.map(|x| x.unwrap()), d.to_array());
    }
}
