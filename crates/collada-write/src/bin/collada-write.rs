//! `collada-write`: reads a rig frame, writes a skinned COLLADA document.

use std::io::Write;
use std::process::ExitCode;

use clap::Parser;
use collada_write::{Options, Version};
use rig_ir::Rig;
use stage_cli::{input_name, Axis, CliError, IoArgs, Log, WriterArgs};

/// Stage 5 of meshrig: write a rig frame (from `skinweights`) as a skinned COLLADA document
/// that Blender, Assimp-based engines, three.js, Maya and 3ds Max import: the original mesh
/// (positions, normals, UVs), one material, the skin controller, the joint tree and, with
/// --demo-animation, a short clip that bends every chain.
///
/// Example: mesh-graph cat.obj | contract | skeletonize | skinweights | collada-write -o cat.dae
#[derive(Debug, Parser)]
#[command(name = "collada-write", version, disable_version_flag = true)]
struct Cli {
    #[command(flatten)]
    io: IoArgs,
    /// COLLADA version to write [1.5.0, 1.4.1 (older importers, OpenSceneGraph)].
    #[arg(long, value_name = "VERSION", default_value = "1.5.0", value_parser = parse_version)]
    version: Version,
    #[command(flatten)]
    writer: WriterArgs,
    /// Name of that unit [default: meter, centimeter, millimeter, inch or foot by the
    /// number of metres, else unit].
    #[arg(long, value_name = "NAME")]
    unit_name: Option<String>,
    /// Timestamp for <created>/<modified> [RFC 3339, e.g. 2026-12-13T10:00:00Z]. Default:
    /// $SOURCE_DATE_EPOCH if set, else 1970-01-01T00:00:00Z, so the same input always
    /// gives the same bytes.
    #[arg(long, value_name = "TIME", value_parser = parse_time)]
    created: Option<String>,
    /// Print the version of collada-write.
    #[arg(short = 'V', long = "tool-version", action = clap::ArgAction::Version)]
    tool_version: Option<bool>,
}

fn parse_version(s: &str) -> Result<Version, String> {
    match s {
        "1.5.0" | "1.5" => Ok(Version::V1_5_0),
        "1.4.1" | "1.4" => Ok(Version::V1_4_1),
        _ => Err(format!("unknown COLLADA version `{s}` (1.5.0 or 1.4.1)")),
    }
}

/// Accepts `YYYY-MM-DDThh:mm:ss` with an optional `Z` or `±hh:mm`.
fn parse_time(s: &str) -> Result<String, String> {
    let b = s.as_bytes();
    let digits =
        |r: std::ops::Range<usize>| b.get(r).is_some_and(|d| d.iter().all(u8::is_ascii_digit));
    let ok = b.len() >= 19
        && digits(0..4)
        && b[4] == b'-'
        && digits(5..7)
        && b[7] == b'-'
        && digits(8..10)
        && b[10] == b'T'
        && digits(11..13)
        && b[13] == b':'
        && digits(14..16)
        && b[16] == b':'
        && digits(17..19)
        && match &s[19..] {
            "" | "Z" => true,
            tz => {
                tz.len() == 6
                    && (tz.starts_with('+') || tz.starts_with('-'))
                    && tz.as_bytes()[3] == b':'
            }
        };
    let num = |r: std::ops::Range<usize>| s[r].parse::<u32>().unwrap_or(u32::MAX);
    let in_calendar = ok && {
        let (y, mo, d) = (num(0..4), num(5..7), num(8..10));
        let leap = (y % 4 == 0 && y % 100 != 0) || y % 400 == 0;
        let days = [31, if leap { 29 } else { 28 }, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31];
        (1..=12).contains(&mo)
            && (1..=days[mo as usize - 1]).contains(&d)
            && num(11..13) < 24
            && num(14..16) < 60
            && num(17..19) < 61
            && (s.len() != 25 || (num(20..22) < 24 && num(23..25) < 60))
    };
    if in_calendar {
        Ok(s.to_string())
    } else {
        Err(format!("`{s}` is not a date-time like 2026-12-13T10:00:00Z"))
    }
}

/// Seconds since 1970 as `YYYY-MM-DDThh:mm:ssZ` (proleptic Gregorian, UTC).
fn utc_from_epoch(secs: i64) -> String {
    let days = secs.div_euclid(86_400);
    let rem = secs.rem_euclid(86_400);
    // Howard Hinnant's civil_from_days.
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z", rem / 3600, rem % 3600 / 60, rem % 60)
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    stage_cli::run_main("collada-write", || run(cli))
}

fn run(cli: Cli) -> Result<(), CliError> {
    cli.writer.check()?;
    let log = Log::new("collada-write", cli.io.quiet);
    let path = cli.io.input.as_deref();
    let shown = input_name(path);
    let created = match (cli.created, std::env::var("SOURCE_DATE_EPOCH")) {
        (Some(c), _) => c,
        (None, Ok(e)) => match e.trim().parse::<i64>() {
            Ok(secs) if (0..253_402_300_800).contains(&secs) => utc_from_epoch(secs),
            _ => {
                return Err(CliError::msg(format!(
                    "SOURCE_DATE_EPOCH={e}: not a number of seconds"
                )))
            }
        },
        (None, Err(_)) => collada_write::DEFAULT_CREATED.to_string(),
    };
    let rig: Rig = stage_cli::read_frame(path)?;
    let declared = Options::for_rig(&rig);
    let progress = std::sync::Arc::new(rig_ir::Progress::default());
    let w = &cli.writer;
    let unit_meter = w.unit_meter.unwrap_or(declared.unit_meter);
    let options = Options {
        version: cli.version,
        demo: w.demo_animation.map(stage_cli::DemoClip::demo),
        demo_degrees: w.demo_degrees,
        created,
        unit_name: cli.unit_name.unwrap_or_else(|| collada_write::unit_name_for(unit_meter).into()),
        unit_meter,
        up_axis: w.up_axis.map_or(declared.up_axis, Axis::up),
        progress: Some(progress.clone()),
    };
    let write = |w: &mut dyn Write| {
        log.watch("writing the document (sections)", &progress, || {
            collada_write::write_document(&rig, &options, w).map_err(std::io::Error::other)
        })
    };
    stage_cli::write_output_with(
        cli.io.output.as_deref(),
        "refusing to print a whole COLLADA document to a terminal: use -o FILE.dae or a pipe",
        write,
    )?;
    // Names that could not go into the document as they are.
    let joints = &rig.skeleton.joints;
    let ids = joints.iter().filter(|j| collada_write::sanitize(&j.name) != j.name).count();
    let changed: Vec<(&str, String)> = joints
        .iter()
        .map(|j| (j.name.as_str(), collada_write::display_name(&j.name, "joint")))
        .filter(|(a, b)| a != b)
        .collect();
    if let Some((from, to)) = changed.first() {
        log.info(format_args!(
            "{} joint names changed to be printable tokens (first: {from:?} -> {to:?})",
            changed.len()
        ));
    }
    if ids > 0 {
        log.info(format_args!(
            "{ids} joint names are not XML ids: kept as node names, their ids and sids sanitised"
        ));
    }
    log.done(format_args!(
        "COLLADA {} from {shown}: {} positions, {} triangles, {} joints{}",
        options.version.attribute(),
        rig.skeleton.contracted.graph.source.positions.len(),
        rig.skeleton.contracted.graph.source.triangles.len(),
        rig.skeleton.joints.len(),
        match options.demo {
            Some(rig_geom::clip::Demo::Walk) => ", walk animation",
            Some(_) => ", demo animation",
            None => "",
        }
    ));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn epoch_seconds_become_utc_dates() {
        assert_eq!(utc_from_epoch(0), "1970-01-01T00:00:00Z");
        assert_eq!(utc_from_epoch(951_782_400), "2000-02-29T00:00:00Z");
        assert_eq!(utc_from_epoch(1_796_947_200 + 3_723), "2026-12-11T01:02:03Z");
    }

    #[test]
    fn timestamps_are_checked() {
        assert!(parse_time("2026-12-13T10:00:00Z").is_ok());
        assert!(parse_time("2026-12-13T10:00:00+01:00").is_ok());
        assert!(parse_time("2026-12-13 10:00").is_err());
        assert!(parse_time("yesterday").is_err());
        assert!(parse_time("2026-13-45T99:99:99Z").is_err());
        assert!(parse_time("2026-02-29T10:00:00Z").is_err());
        assert!(parse_time("2028-02-29T23:59:60Z").is_ok());
        assert!(parse_time("2026-12-13T10:00:00+25:00").is_err());
    }
}
