//! `row-follow field import WORLD.sdf`: a plant map (CSV, see
//! docs/field-files.md) from a Gazebo SDF world.
//!
//! Every `<model>` and `<include>` directly in a `<world>` is a candidate;
//! its name (`<include>`: its `<name>`, else the model its `<uri>` names) is
//! matched against the crop, weed and obstacle globs, in that order, and
//! its `<pose>`'s x and y give where it stands. The defaults match the names
//! the Field Robot Event's world generator gives its models (`maize_01_0004`,
//! `ghost_nettle_0012`, `coke_can_0003`). Models that match nothing (the
//! ground, the sun, markers) are left out.
//!
//! The world's frame is turned into the field-local one of a plant map: x
//! along the rows (their direction from each crop plant to its nearest
//! neighbour, averaged as an axis), y to the left, the origin at the crop
//! plants' smallest field-local x and y. The transform goes to stderr.

use std::io::Write;
use std::path::{Path, PathBuf};

use clap::{Args, Subcommand};
use glob::Pattern;

use super::output::note;
use super::CliError;

/// Largest world file read, bytes.
pub const MAX_WORLD_BYTES: u64 = 64 << 20;

/// Crop model names of the Field Robot Event's worlds.
pub const DEFAULT_CROP: [&str; 2] = ["maize_*", "ghost_maize_*"];
/// Weed model names of the Field Robot Event's worlds (numbered
/// instances, and the bare model an unnamed `<include>` names).
pub const DEFAULT_WEED: [&str; 8] = [
    "nettle",
    "unknown_weed",
    "nettle_*",
    "unknown_weed_*",
    "dandelion_*",
    "ghost_nettle_*",
    "ghost_unknown_weed_*",
    "ghost_dandelion_*",
];
/// Obstacle (litter) model names of the Field Robot Event's worlds.
pub const DEFAULT_OBSTACLE: [&str; 21] = [
    "ale",
    "beer",
    "coke_can",
    "retro_pepsi_can",
    "box",
    "stone_01",
    "stone_02",
    "ale_*",
    "beer_*",
    "coke_can_*",
    "retro_pepsi_can_*",
    "box_*",
    "stone_01_*",
    "stone_02_*",
    "ghost_ale_*",
    "ghost_beer_*",
    "ghost_coke_can_*",
    "ghost_retro_pepsi_can_*",
    "ghost_box_*",
    "ghost_stone_01_*",
    "ghost_stone_02_*",
];

/// `row-follow field …`
#[derive(Args, Debug)]
pub struct FieldArgs {
    #[command(subcommand)]
    command: FieldCommand,
}

#[derive(Subcommand, Debug)]
enum FieldCommand {
    /// Print a plant map (CSV) of a Gazebo SDF world on stdout.
    Import(ImportArgs),
}

/// `row-follow field import WORLD.sdf [--crop GLOB]… [--weed GLOB]… [--obstacle GLOB]…`
#[derive(Args, Debug)]
pub struct ImportArgs {
    /// The SDF world file.
    world: PathBuf,
    /// Model names that are crop plants (repeatable; default: the Field
    /// Robot Event's maize models).
    #[arg(long, value_name = "GLOB")]
    crop: Vec<String>,
    /// Model names that are weeds (repeatable; default: nettle, unknown_weed,
    /// dandelion).
    #[arg(long, value_name = "GLOB")]
    weed: Vec<String>,
    /// Model names that are obstacles (repeatable; default: the cans,
    /// bottles, boxes and stones).
    #[arg(long, value_name = "GLOB")]
    obstacle: Vec<String>,
}

/// Which globs make a name a crop, weed or obstacle.
#[derive(Debug)]
pub struct Globs {
    crop: Vec<Pattern>,
    weed: Vec<Pattern>,
    obstacle: Vec<Pattern>,
}

impl Globs {
    /// The globs given, each kind defaulting to the Field Robot Event's
    /// names; a glob that does not parse is named.
    pub fn new(crop: &[String], weed: &[String], obstacle: &[String]) -> Result<Globs, String> {
        fn compile(
            option: &str,
            given: &[String],
            default: &[&str],
        ) -> Result<Vec<Pattern>, String> {
            let texts: Vec<String> = if given.is_empty() {
                default.iter().map(|s| s.to_string()).collect()
            } else {
                given.to_vec()
            };
            texts
                .iter()
                .map(|t| {
                    Pattern::new(t).map_err(|e| format!("--{option} {t:?} is not a glob: {e}"))
                })
                .collect()
        }
        Ok(Globs {
            crop: compile("crop", crop, &DEFAULT_CROP)?,
            weed: compile("weed", weed, &DEFAULT_WEED)?,
            obstacle: compile("obstacle", obstacle, &DEFAULT_OBSTACLE)?,
        })
    }

    fn kind(&self, name: &str) -> Option<&'static str> {
        let any = |ps: &[Pattern]| ps.iter().any(|p| p.matches(name));
        if any(&self.crop) {
            Some("crop")
        } else if any(&self.weed) {
            Some("weed")
        } else if any(&self.obstacle) {
            Some("obstacle")
        } else {
            None
        }
    }
}

/// A world turned into a plant map.
#[derive(Debug, PartialEq)]
pub struct Imported {
    /// `(x, y, kind)` in field-local metres.
    pub plants: Vec<(f64, f64, &'static str)>,
    /// Direction of the rows in the world, radians.
    pub rows_angle: f64,
    /// World point that is the field-local origin, metres.
    pub origin: (f64, f64),
    /// Models left out as a second model at the same place.
    pub duplicates: usize,
}

impl Imported {
    /// The CSV text.
    pub fn csv(&self) -> String {
        let mut out = String::from("x_m,y_m,kind\n");
        for (x, y, kind) in &self.plants {
            out.push_str(&format!("{x:.4},{y:.4},{kind}\n"));
        }
        out
    }
}

/// x and y of a `<pose>` text (six numbers, or seven with a quaternion).
fn pose_xy(text: &str) -> Result<(f64, f64), String> {
    let numbers: Result<Vec<f64>, _> = text.split_whitespace().map(str::parse::<f64>).collect();
    match numbers {
        Ok(v)
            if (v.len() == 6 || v.len() == 7 || v.len() == 3)
                && v.iter().all(|n| n.is_finite()) =>
        {
            Ok((v[0], v[1]))
        }
        _ => Err(format!(
            "has a pose {:?} that is not 3, 6 or 7 finite numbers",
            excerpt(text)
        )),
    }
}

fn excerpt(text: &str) -> String {
    crate::excerpt::excerpt(text.trim()).to_string()
}

/// The plants of the SDF world `text`, in field-local coordinates.
pub fn import_world(text: &str, globs: &Globs) -> Result<Imported, String> {
    let doc = roxmltree::Document::parse(text).map_err(|e| format!("is not XML: {e}"))?;
    let root = doc.root_element();
    if root.tag_name().name() != "sdf" {
        return Err(format!(
            "is not an SDF file (its root element is <{}>, not <sdf>)",
            excerpt(root.tag_name().name())
        ));
    }
    let mut world_plants: Vec<(f64, f64, &'static str)> = Vec::new();
    let worlds: Vec<_> = root
        .children()
        .filter(|n| n.has_tag_name("world"))
        .collect();
    if worlds.is_empty() {
        return Err("has no <world>".into());
    }
    for world in worlds {
        for node in world.children().filter(|n| n.is_element()) {
            let child_text = |tag: &str| {
                node.children()
                    .find(|c| c.has_tag_name(tag))
                    .and_then(|c| c.text())
                    .map(str::trim)
            };
            let name = match node.tag_name().name() {
                "model" => node.attribute("name").map(str::to_string),
                "include" => child_text("name").map(str::to_string).or_else(|| {
                    child_text("uri").map(|u| {
                        u.trim_start_matches("model://")
                            .trim_end_matches('/')
                            .rsplit('/')
                            .next()
                            .unwrap_or(u)
                            .to_string()
                    })
                }),
                _ => continue,
            };
            let Some(name) = name else { continue };
            let Some(kind) = globs.kind(&name) else {
                continue;
            };
            let (x, y) = match child_text("pose") {
                Some(p) => pose_xy(p).map_err(|e| format!("model {:?} {e}", excerpt(&name)))?,
                None => (0.0, 0.0),
            };
            world_plants.push((x, y, kind));
        }
    }
    let crops: Vec<(f64, f64)> = world_plants
        .iter()
        .filter(|p| p.2 == "crop")
        .map(|p| (p.0, p.1))
        .collect();
    if crops.len() < 2 {
        return Err(format!(
            "has {} crop model{} among its models (names matched by --crop), too few for rows",
            crops.len(),
            if crops.len() == 1 { "" } else { "s" }
        ));
    }
    let rows_angle = rows_direction(&crops);
    let (c, s) = (rows_angle.cos(), rows_angle.sin());
    let local = |(x, y): (f64, f64)| (c * x + s * y, -s * x + c * y);
    let (mut x0, mut y0) = (f64::INFINITY, f64::INFINITY);
    for &p in &crops {
        let (u, v) = local(p);
        x0 = x0.min(u);
        y0 = y0.min(v);
    }
    let origin = (c * x0 - s * y0, s * x0 + c * y0);
    let mut plants: Vec<(f64, f64, &'static str)> = Vec::with_capacity(world_plants.len());
    let mut seen = std::collections::HashSet::new();
    let mut duplicates = 0;
    for (x, y, kind) in world_plants {
        let (u, v) = local((x, y));
        let p = (u - x0, v - y0, kind);
        // One model per millimetre cell (a plant and its ghost, say).
        if seen.insert(((p.0 * 1000.0).round() as i64, (p.1 * 1000.0).round() as i64)) {
            plants.push(p);
        } else {
            duplicates += 1;
        }
    }
    Ok(Imported {
        plants,
        rows_angle,
        origin,
        duplicates,
    })
}

/// The rows' direction: each crop plant's vector to its nearest neighbour,
/// averaged as an axis (doubled angles), in (-90°, 90°].
fn rows_direction(crops: &[(f64, f64)]) -> f64 {
    // A grid of 0.5 m cells finds neighbours within a row cheaply.
    let cell = |p: (f64, f64)| ((p.0 / 0.5).floor() as i64, (p.1 / 0.5).floor() as i64);
    let mut grid: std::collections::HashMap<(i64, i64), Vec<usize>> = Default::default();
    for (i, &p) in crops.iter().enumerate() {
        grid.entry(cell(p)).or_default().push(i);
    }
    let (mut sx, mut sy) = (0.0f64, 0.0f64);
    for (i, &p) in crops.iter().enumerate() {
        let (cx, cy) = cell(p);
        let mut best: Option<(f64, (f64, f64))> = None;
        for dx in -1..=1 {
            for dy in -1..=1 {
                for &j in grid.get(&(cx + dx, cy + dy)).map_or(&[][..], |v| v) {
                    let q = crops[j];
                    let d = (q.0 - p.0).hypot(q.1 - p.1);
                    if j != i && d > 1e-6 && best.map_or(true, |b| d < b.0) {
                        best = Some((d, (q.0 - p.0, q.1 - p.1)));
                    }
                }
            }
        }
        if let Some((_, (vx, vy))) = best {
            let a = vy.atan2(vx);
            sx += (2.0 * a).cos();
            sy += (2.0 * a).sin();
        }
    }
    let mut angle = 0.5 * sy.atan2(sx);
    if angle <= -std::f64::consts::FRAC_PI_2 + 1e-9 {
        angle += std::f64::consts::PI;
    }
    angle
}

/// Runs `row-follow field …`.
pub fn run(args: &FieldArgs) -> Result<(), CliError> {
    match &args.command {
        FieldCommand::Import(a) => import(a),
    }
}

fn import(args: &ImportArgs) -> Result<(), CliError> {
    let path: &Path = &args.world;
    let bad = |m: String| CliError::BadInput(format!("world file {}: {m}", path.display()));
    let globs = Globs::new(&args.crop, &args.weed, &args.obstacle).map_err(CliError::BadInput)?;
    let meta = std::fs::metadata(path).map_err(|e| bad(format!("cannot be read: {e}")))?;
    if meta.len() > MAX_WORLD_BYTES {
        return Err(bad(format!(
            "is {} bytes long, more than the {MAX_WORLD_BYTES} bytes a world may have",
            meta.len()
        )));
    }
    let text = std::fs::read_to_string(path).map_err(|e| bad(format!("cannot be read: {e}")))?;
    let imported = import_world(&text, &globs).map_err(bad)?;
    note(format!(
        "{}: {} models; field-local x = cos a·(X − X0) + sin a·(Y − Y0), y = −sin a·(X − X0) + cos a·(Y − Y0) with the rows along a = {:.2}° in the world and (X0, Y0) = ({:.3}, {:.3}) m{}",
        path.display(),
        imported.plants.len(),
        imported.rows_angle.to_degrees(),
        imported.origin.0,
        imported.origin.1,
        if imported.duplicates > 0 {
            format!("; {} models at the place of another left out", imported.duplicates)
        } else {
            String::new()
        }
    ));
    let mut out = std::io::stdout().lock();
    match out
        .write_all(imported.csv().as_bytes())
        .and_then(|()| out.flush())
    {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        Err(e) => Err(CliError::Runtime(format!(
            "cannot write the plant map: {e}"
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn defaults() -> Globs {
        Globs::new(&[], &[], &[]).unwrap()
    }

    /// A world like the Field Robot Event's: three rows along the world's
    /// +y, 0.75 m apart, a weed, a can, a ghost plant, the ground and the sun.
    fn world() -> String {
        let mut s = String::from(
            "<?xml version=\"1.0\"?>\n<sdf version=\"1.9\"><world name=\"w\">\n<light name=\"sun\"><pose>0 0 10 0 0 0</pose></light>\n<model name=\"heightmap\"><static>true</static></model>\n",
        );
        let mut k = 0;
        for row in 0..3 {
            for i in 0..20 {
                let (x, y) = (10.0 + 0.75 * f64::from(row), 5.0 + 0.15 * f64::from(i));
                s.push_str(&format!(
                    "<include><uri>model://maize_01</uri><pose>{x} {y} 0 0 0 1.2</pose><name>maize_01_{k:04}</name><static>false</static></include>\n"
                ));
                k += 1;
            }
        }
        s.push_str("<model name=\"ghost_maize_02_0099\"><pose>11.5 9 0 0 0 0</pose></model>\n");
        s.push_str("<include><uri>model://nettle</uri><pose>10.4 6 0 0 0 0</pose><name>nettle_0000</name></include>\n");
        s.push_str(
            "<include><uri>model://coke_can</uri><pose>10.3 7 0.025 1.57 0 0</pose></include>\n",
        );
        s.push_str("</world></sdf>\n");
        s
    }

    #[test]
    fn a_world_becomes_field_local_plants() {
        let m = import_world(&world(), &defaults()).unwrap();
        assert_eq!(m.plants.len(), 63, "{m:?}");
        assert!(
            (m.rows_angle.to_degrees() - 90.0).abs() < 1e-6,
            "{}",
            m.rows_angle
        );
        // Rows run along x; the first row (world x = 10) is the leftmost
        // (largest y) when facing world +y.
        let crops: Vec<_> = m.plants.iter().filter(|p| p.2 == "crop").collect();
        assert_eq!(crops.len(), 61);
        let first = crops[0];
        assert!(
            first.0.abs() < 1e-9 && (first.1 - 1.5).abs() < 1e-9,
            "{first:?}"
        );
        let weed = m.plants.iter().find(|p| p.2 == "weed").unwrap();
        assert!(
            (weed.0 - 1.0).abs() < 1e-9 && (weed.1 - 1.1).abs() < 1e-9,
            "{weed:?}"
        );
        // The can, an include without a name, is named by its model.
        assert_eq!(m.plants.iter().filter(|p| p.2 == "obstacle").count(), 1);
        // The CSV reads back as a plant map.
        let map = row_sim::PlantMap::from_csv(m.csv().as_bytes()).unwrap();
        assert_eq!(map.plants.len(), 63);
    }

    #[test]
    fn globs_choose_the_kinds() {
        let g = Globs::new(
            &["maize_01_00[01]*".into()],
            &["nothing".into()],
            &["*".into()],
        )
        .unwrap();
        let m = import_world(&world(), &g).unwrap();
        let crops = m.plants.iter().filter(|p| p.2 == "crop").count();
        assert_eq!(crops, 20);
        assert!(Globs::new(&["[".into()], &[], &[])
            .unwrap_err()
            .contains("--crop"));
    }

    #[test]
    fn bad_worlds_are_refused_in_a_sentence() {
        for (text, words) in [
            ("not xml", "is not XML"),
            ("<world/>", "not an SDF file"),
            ("<sdf/>", "has no <world>"),
            (
                "<sdf><world><model name=\"maize_1\"><pose>1 x</pose></model></world></sdf>",
                "pose",
            ),
            (
                "<sdf><world><model name=\"maize_1\"/></world></sdf>",
                "too few",
            ),
        ] {
            let e = import_world(text, &defaults()).unwrap_err();
            assert!(e.contains(words), "{text}: {e}");
        }
    }
}
