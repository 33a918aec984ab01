//! What every meshrig binary shares.
//!
//! - input from a path or stdin (refusing an interactive terminal), at most
//!   `--max-input-gib`; output to `-o PATH` or stdout (refusing to write binary to a
//!   terminal);
//! - atomic file output: a temporary file beside the target, renamed into place only
//!   when everything was written, removed otherwise — also on SIGINT, SIGTERM, SIGHUP;
//! - one line on stderr per error (control characters escaped), prefixed by the tool's
//!   name; exit code 1 for bad input, 2 for usage (clap's, and option values out of range);
//! - progress lines on stderr unless `--quiet`.

use std::fmt::Display;
use std::io::{IsTerminal, Read, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// Flags every stage binary takes.
#[derive(Debug, Clone, clap::Args)]
pub struct IoArgs {
    /// Input file (default: standard input).
    #[arg(value_name = "INPUT")]
    pub input: Option<PathBuf>,
    /// Output file (default: standard output). Written atomically.
    #[arg(short, long, value_name = "PATH")]
    pub output: Option<PathBuf>,
    /// No progress lines on stderr (errors are still printed).
    #[arg(short, long)]
    pub quiet: bool,
    /// Refuse input (a file, standard input, or what a .gz inflates to) larger than this
    /// many GiB.
    #[arg(long, value_name = "GIB", default_value = "4", value_parser = parse_max_input)]
    pub max_input_gib: u64,
}

static MAX_INPUT: std::sync::atomic::AtomicU64 =
    std::sync::atomic::AtomicU64::new(DEFAULT_MAX_INPUT);

/// The default input limit: 4 GiB.
pub const DEFAULT_MAX_INPUT: u64 = 4 << 30;

/// The input limit in bytes (`--max-input-gib`; parsing the option sets it, so every
/// binary with [`IoArgs`] has it without a call of its own).
pub fn max_input_bytes() -> u64 {
    MAX_INPUT.load(std::sync::atomic::Ordering::Relaxed)
}

fn parse_max_input(s: &str) -> Result<u64, String> {
    let gib: u64 = s.parse().map_err(|_| format!("`{s}` is not a whole number of GiB"))?;
    if !(1..=1024).contains(&gib) {
        return Err(format!("{gib}: must be 1 to 1024"));
    }
    MAX_INPUT.store(gib << 30, std::sync::atomic::Ordering::Relaxed);
    Ok(gib)
}

/// An error to show the user: one line, already naming the file it is about (bad input,
/// exit 1), or naming the option (bad usage, exit 2).
#[derive(Debug)]
pub struct CliError {
    pub message: String,
    pub usage: bool,
}

impl CliError {
    /// `"{file}: {err}"`, with the error's source chain joined by `: `.
    pub fn about(file: &str, err: &dyn std::error::Error) -> CliError {
        CliError::msg(format!("{file}: {}", chain(err)))
    }

    pub fn msg(m: impl Display) -> CliError {
        CliError { message: m.to_string(), usage: false }
    }

    /// A bad option value: exit code 2, like clap's own usage errors.
    pub fn usage(err: &dyn std::error::Error) -> CliError {
        CliError { message: chain(err), usage: true }
    }
}

impl Display for CliError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

/// An error and its causes on one line, skipping causes already in the message.
pub fn chain(err: &dyn std::error::Error) -> String {
    let mut s = err.to_string();
    let mut cur = err.source();
    while let Some(e) = cur {
        let m = e.to_string();
        if !s.contains(&m) {
            s.push_str(": ");
            s.push_str(&m);
        }
        cur = e.source();
    }
    s.replace('\n', " ")
}

/// Runs a binary's body; prints the error as one line and maps it to exit code 1 (bad
/// input) or 2 (bad usage). Installs the signal cleanup of partial output files first.
pub fn run_main(tool: &'static str, body: impl FnOnce() -> Result<(), CliError>) -> ExitCode {
    install_signal_cleanup(tool);
    match body() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{tool}: error: {}", one_line(&e.message));
            ExitCode::from(if e.usage { 2 } else { 1 })
        }
    }
}

/// `text` with control characters escaped (`\n`, `\u{1b}`, ...): a message is always
/// one line, and a file name cannot forge a second one or move the terminal's cursor.
pub fn one_line(text: &str) -> String {
    if !text.chars().any(char::is_control) {
        return text.to_string();
    }
    text.chars()
        .map(|c| if c.is_control() { c.escape_debug().to_string() } else { c.to_string() })
        .collect()
}

/// A path as messages show it: lossy UTF-8, control characters escaped.
pub fn show_path(p: &Path) -> String {
    one_line(&p.display().to_string())
}

/// What the input is called in messages.
pub fn input_name(path: Option<&Path>) -> String {
    path.map_or_else(|| "<stdin>".to_string(), show_path)
}

/// Reads the whole input, from `path` or stdin, refusing more than [`max_input_bytes`].
pub fn read_input(path: Option<&Path>) -> Result<Vec<u8>, CliError> {
    let limit = max_input_bytes();
    let shown = input_name(path);
    let too_big = || {
        CliError::msg(format!(
            "{shown}: larger than the input limit of {} GiB (raise it with --max-input-gib)",
            limit >> 30
        ))
    };
    let io = |e: std::io::Error| CliError::msg(format!("{shown}: {e}"));
    let mut buf = Vec::new();
    match path {
        Some(p) => {
            let file = std::fs::File::open(p).map_err(io)?;
            let len = file.metadata().map_err(io)?.len();
            if len > limit {
                return Err(too_big());
            }
            buf.try_reserve_exact(len as usize).map_err(|_| {
                CliError::msg(format!("{shown}: cannot allocate {len} bytes to read it"))
            })?;
            file.take(limit + 1).read_to_end(&mut buf).map_err(io)?;
        }
        None => {
            let stdin = std::io::stdin();
            if stdin.is_terminal() {
                return Err(CliError::msg("no input: give a file, or pipe one in (see --help)"));
            }
            stdin.lock().take(limit + 1).read_to_end(&mut buf).map_err(io)?;
        }
    }
    if buf.len() as u64 > limit {
        return Err(too_big());
    }
    Ok(buf)
}

/// Writes what `fill` writes to `path` atomically ([`write_atomic_with`]), or to stdout
/// through a 1 MiB buffer, like a file's (stdout alone flushes at every newline) — never
/// to a terminal: then `refusal` is the error, with nothing written.
pub fn write_output_with(
    path: Option<&Path>,
    refusal: &str,
    fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<(), CliError> {
    match path {
        Some(p) => write_atomic_with(p, fill),
        None => {
            let stdout = std::io::stdout();
            if stdout.is_terminal() {
                return Err(CliError::msg(refusal));
            }
            let mut w = std::io::BufWriter::with_capacity(1 << 20, stdout.lock());
            fill(&mut w)
                .and_then(|()| w.flush())
                .map_err(|e| CliError::msg(format!("<stdout>: {e}")))
        }
    }
}

/// The temporary files being written, so that a signal can remove them.
static TEMP_FILES: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());

fn temp_files() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    TEMP_FILES.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// A temporary file beside its target that deletes itself unless committed, and that a
/// SIGINT/SIGTERM/SIGHUP deletes too (see [`install_signal_cleanup`]).
struct TempFile {
    path: PathBuf,
    committed: bool,
}

impl TempFile {
    fn new(path: PathBuf) -> TempFile {
        temp_files().push(path.clone());
        TempFile { path, committed: false }
    }

    /// Renames it over `target`; from then on it is the target, not a temporary file.
    fn commit(&mut self, target: &Path) -> std::io::Result<()> {
        let mut list = temp_files();
        std::fs::rename(&self.path, target)?;
        list.retain(|p| p != &self.path);
        self.committed = true;
        Ok(())
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        if !self.committed {
            let mut list = temp_files();
            let _ = std::fs::remove_file(&self.path);
            list.retain(|p| p != &self.path);
        }
    }
}

/// On SIGINT, SIGTERM or SIGHUP: removes every temporary file being written, says so on
/// stderr and exits with 128 + the signal's number. SIGXFSZ (the file size limit) is
/// caught so that the write fails with "File too large" and the usual error path removes
/// the file. Only SIGKILL (and a power cut) can leave a `.NAME.PID.tmp` beside a target.
/// [`run_main`] installs it; it is idempotent.
pub fn install_signal_cleanup(tool: &'static str) {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        #[cfg(unix)]
        {
            use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM, SIGXFSZ};
            let Ok(mut signals) =
                signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP, SIGXFSZ])
            else {
                return;
            };
            let spawned = std::thread::Builder::new().name("signals".into()).spawn(move || {
                for sig in signals.forever() {
                    if sig == SIGXFSZ {
                        continue;
                    }
                    let list = temp_files();
                    for p in list.iter() {
                        let _ = std::fs::remove_file(p);
                    }
                    let name = match sig {
                        SIGINT => "SIGINT",
                        SIGTERM => "SIGTERM",
                        _ => "SIGHUP",
                    };
                    eprintln!(
                        "{tool}: interrupted by {name}; {} partial file(s) removed",
                        list.len()
                    );
                    std::process::exit(128 + sig);
                }
            });
            drop(spawned);
        }
        #[cfg(not(unix))]
        let _ = tool;
    });
}

/// Writes to a sibling temporary file, then renames it over `path`.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), CliError> {
    write_atomic_with(path, |w| w.write_all(bytes))
}

/// Like [`write_atomic`], with a writer callback (for streamed output).
///
/// A target that exists and is not a regular file (`/dev/null`, a FIFO, a terminal) is
/// written in place: renaming over it would replace the device with a file.
pub fn write_atomic_with(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<(), CliError> {
    let shown = show_path(path);
    let err = |e: std::io::Error| CliError::msg(format!("{shown}: {e}"));
    if let Ok(meta) = std::fs::metadata(path) {
        if meta.is_dir() {
            return Err(CliError::msg(format!("{shown}: is a directory")));
        }
        if !meta.is_file() {
            let file = std::fs::OpenOptions::new().write(true).open(path).map_err(err)?;
            let mut w = std::io::BufWriter::new(file);
            return fill(&mut w).and_then(|()| w.flush()).map_err(err);
        }
    }
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let file_name =
        path.file_name().ok_or_else(|| CliError::msg(format!("{shown}: not a file path")))?;
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(file_name);
    tmp_name.push(format!(".{}.tmp", std::process::id()));
    let mut tmp = TempFile::new(dir.join(tmp_name));
    {
        let file = std::fs::File::create(&tmp.path).map_err(err)?;
        let mut w = std::io::BufWriter::with_capacity(1 << 20, file);
        fill(&mut w).map_err(err)?;
        let file = w.into_inner().map_err(|e| err(e.into_error()))?;
        file.sync_all().map_err(err)?;
    }
    // Test hook: hold the finished temporary file this long before the rename, so that a
    // test can signal the process mid-write.
    if let Some(ms) = std::env::var("MESHRIG_TEST_STALL_WRITE_MS").ok().and_then(|v| v.parse().ok())
    {
        std::thread::sleep(std::time::Duration::from_millis(ms));
    }
    tmp.commit(path).map_err(err)?;
    Ok(())
}

/// Progress and log lines on stderr.
#[derive(Debug)]
pub struct Log {
    tool: &'static str,
    quiet: bool,
    start: Instant,
}

impl Log {
    pub fn new(tool: &'static str, quiet: bool) -> Log {
        Log { tool, quiet, start: Instant::now() }
    }

    pub fn quiet(&self) -> bool {
        self.quiet
    }

    pub fn info(&self, msg: impl Display) {
        if !self.quiet {
            eprintln!("{}: {msg}", self.tool);
        }
    }

    /// A closing line with wall time and peak memory.
    pub fn done(&self, what: impl Display) {
        let secs = self.start.elapsed().as_secs_f64();
        match peak_rss_mib() {
            Some(m) => self.info(format_args!("{what} in {secs:.2} s, peak memory {m:.0} MiB")),
            None => self.info(format_args!("{what} in {secs:.2} s")),
        }
    }
}

impl Log {
    /// A progress meter for one long phase (see [`Meter`]).
    pub fn meter(&self, label: impl Into<String>) -> Meter<'_> {
        use std::io::IsTerminal;
        Meter {
            log: self,
            label: label.into(),
            start: Instant::now(),
            tty: std::io::stderr().is_terminal(),
            last: None,
            decile: 0,
            shown: false,
        }
    }
}

impl Log {
    /// Runs `work` while a helper thread shows `progress` as a [`Meter`] labelled
    /// `label` (`work` runs on this thread: it need not be `Send`).
    pub fn watch<T>(
        &self,
        label: &str,
        progress: &rig_ir::Progress,
        work: impl FnOnce() -> T,
    ) -> T {
        use std::sync::atomic::{AtomicBool, Ordering};
        let stop = AtomicBool::new(false);
        std::thread::scope(|scope| {
            let helper = scope.spawn(|| {
                let mut meter = self.meter(label);
                while !stop.load(Ordering::Relaxed) {
                    meter.set(progress.fraction());
                    std::thread::park_timeout(std::time::Duration::from_millis(10));
                }
            });
            // Stops the meter at once however `work` ends (a panic too: the scope waits
            // for the helper).
            struct Stop<'a>(&'a AtomicBool, std::thread::Thread);
            impl Drop for Stop<'_> {
                fn drop(&mut self) {
                    self.0.store(true, Ordering::Relaxed);
                    self.1.unpark();
                }
            }
            let _stop = Stop(&stop, helper.thread().clone());
            work()
        })
    }
}

/// Progress of one long phase on stderr, quiet for the first second (short phases print
/// nothing): then, on a terminal, one line rewritten in place (`skeletonize: collapsing
/// 42 % (3.1 s)`) at most ten times a second; otherwise a plain line at every tenth.
#[derive(Debug)]
pub struct Meter<'a> {
    log: &'a Log,
    label: String,
    start: Instant,
    tty: bool,
    last: Option<Instant>,
    decile: u32,
    shown: bool,
}

impl Meter<'_> {
    /// The phase is `fraction` (0 to 1) done.
    pub fn set(&mut self, fraction: f64) {
        if self.log.quiet {
            return;
        }
        let secs = self.start.elapsed().as_secs_f64();
        if secs < 1.0 {
            return;
        }
        let pct = (100.0 * fraction).clamp(0.0, 100.0);
        if self.tty {
            if self.last.is_some_and(|t| t.elapsed().as_secs_f64() < 0.1) {
                return;
            }
            self.last = Some(Instant::now());
            eprint!("\r{}: {} {pct:3.0} % ({secs:.1} s)\x1b[K", self.log.tool, self.label);
            self.shown = true;
        } else {
            let decile = (pct / 10.0) as u32;
            if decile > self.decile && decile < 10 {
                self.decile = decile;
                eprintln!("{}: {} {pct:.0} % ({secs:.1} s)", self.log.tool, self.label);
            }
        }
    }
}

impl Drop for Meter<'_> {
    fn drop(&mut self) {
        if self.shown {
            // The meter's line gives way to the next message.
            eprint!("\r\x1b[K");
        }
    }
}

/// Peak resident set size of this process in MiB (Linux `VmHWM`), if known.
pub fn peak_rss_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

/// Reads a frame of kind `T` from `path` or stdin, with a message naming the input.
pub fn read_frame<T: rig_ir::Payload>(path: Option<&Path>) -> Result<T, CliError> {
    let bytes = read_input(path)?;
    rig_ir::decode_payload::<T>(&bytes).map_err(|e| CliError::about(&input_name(path), &e))
}

/// Encodes `value` and writes it to `path` or stdout.
pub fn write_frame<T: rig_ir::Payload>(path: Option<&Path>, value: &T) -> Result<usize, CliError> {
    rig_ir::validate_frame(value).map_err(|e| CliError::msg(chain(&e)))?;
    // Streamed into the file or the pipe: the frame is never whole in memory.
    let mut size = 0;
    let refusal = "refusing to write a binary frame to a terminal: use -o PATH or a pipe";
    write_output_with(path, refusal, |w| {
        // A buffer of a concrete type: the encoder's many small writes are inlined copies,
        // not calls through `dyn Write`.
        let mut w = std::io::BufWriter::with_capacity(1 << 20, w);
        size = rig_ir::write_unvalidated(value, &mut w)
            .map_err(|e| std::io::Error::other(chain(&e)))?;
        w.flush()
    })?;
    Ok(size)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Writing to /dev/null must leave it the device it is (a rename over it, as root,
    /// would turn it into a regular file and break every program on the machine).
    #[cfg(unix)]
    #[test]
    fn writing_to_a_device_keeps_the_device() {
        use std::os::unix::fs::FileTypeExt;
        let dev = Path::new("/dev/null");
        if !std::fs::metadata(dev).map(|m| m.file_type().is_char_device()).unwrap_or(false) {
            panic!("/dev/null is not a character device on this machine (restore it: mknod -m 666 /dev/null c 1 3)");
        }
        write_atomic(dev, b"discarded").unwrap();
        assert!(std::fs::metadata(dev).unwrap().file_type().is_char_device());
        assert_eq!(std::fs::read(dev).unwrap(), b"");
    }

    #[test]
    fn atomic_write_leaves_no_file_on_error() {
        let dir = std::env::temp_dir().join(format!("stage-cli-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let target = dir.join("out.bin");
        let r = write_atomic_with(&target, |w| {
            w.write_all(b"partial")?;
            Err(std::io::Error::other("boom"))
        });
        assert!(r.is_err());
        assert!(!target.exists());
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0, "temp file left behind");
        write_atomic(&target, b"ok").unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"ok");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

/// An axis on the command line (`--up-axis x|y|z`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Axis {
    X,
    Y,
    Z,
}

impl Axis {
    pub fn up(self) -> rig_geom::UpAxis {
        match self {
            Axis::X => rig_geom::UpAxis::X,
            Axis::Y => rig_geom::UpAxis::Y,
            Axis::Z => rig_geom::UpAxis::Z,
        }
    }
}

/// The writers' demo clips.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum DemoClip {
    Bend,
    Walk,
}

impl DemoClip {
    pub fn demo(self) -> rig_geom::clip::Demo {
        match self {
            DemoClip::Bend => rig_geom::clip::Demo::Bend,
            DemoClip::Walk => rig_geom::clip::Demo::Walk,
        }
    }
}

/// Options both writers (`collada-write`, `gltf-write`) take.
#[derive(Debug, Clone, clap::Args)]
pub struct WriterArgs {
    /// Add a one-second demo clip: `bend` (the default when no CLIP is given) bends every
    /// joint with a parent and a child; `walk` plays a walk cycle written against Mixamo's
    /// names on a rig `skeletonize` named as a biped (any --names scheme).
    #[arg(long, value_enum, value_name = "CLIP", num_args = 0..=1, default_missing_value = "bend")]
    pub demo_animation: Option<DemoClip>,
    /// How far the bend clip bends each joint, in degrees.
    #[arg(
        long,
        value_name = "DEG",
        default_value_t = 30.0,
        requires = "demo_animation",
        allow_negative_numbers = true
    )]
    pub demo_degrees: f64,
    /// The mesh's up axis: COLLADA records it as <up_axis> (the data is never rotated),
    /// glTF turns the model so that it is +y [default: the axis the mesh file declared
    /// (glTF, COLLADA, FBX), else the one skeletonize found the named body standing along
    /// (+x, +y or +z), else y].
    #[arg(long, value_enum, value_name = "AXIS")]
    pub up_axis: Option<Axis>,
    /// Metres per unit of the mesh's coordinates: COLLADA records it as <unit>, glTF
    /// scales the model to metres [default: what the mesh file declared, else 1].
    #[arg(long, value_name = "METERS")]
    pub unit_meter: Option<f64>,
}

impl WriterArgs {
    /// The values clap cannot check: a usage error naming the option.
    pub fn check(&self) -> Result<(), CliError> {
        let usage = |m: String| Err(CliError { message: m, usage: true });
        if let Some(m) = self.unit_meter.filter(|m| !(m.is_finite() && *m > 0.0)) {
            return usage(format!("--unit-meter {m}: must be a positive number"));
        }
        if !self.demo_degrees.is_finite() {
            return usage(format!("--demo-degrees {}: must be finite", self.demo_degrees));
        }
        Ok(())
    }
}
