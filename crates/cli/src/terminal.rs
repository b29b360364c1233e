//! The terminal: a progress bar, and a logger that hides it while a line is written.

use indicatif::{ProgressBar, ProgressStyle};
use springsph_scenes::Progress;

/// Logs through env_logger, hiding the progress bar while a line is written so that log lines
/// and the bar never share a terminal line.
struct BarLogger {
    inner: env_logger::Logger,
    bar: ProgressBar,
}

impl log::Log for BarLogger {
    fn enabled(&self, metadata: &log::Metadata) -> bool {
        self.inner.enabled(metadata)
    }

    fn log(&self, record: &log::Record) {
        if self.inner.matches(record) {
            self.bar.suspend(|| self.inner.log(record));
        }
    }

    fn flush(&self) {
        self.inner.flush();
    }
}

/// Installs the logger: errors only with `quiet`, else info, debug (`-v`) or trace (`-vv`);
/// `SPRINGSPH_LOG` overrides.
pub fn init_logging(verbose: u8, quiet: bool, bar: ProgressBar) {
    let level = match (quiet, verbose) {
        (true, _) => log::LevelFilter::Error,
        (false, 0) => log::LevelFilter::Info,
        (false, 1) => log::LevelFilter::Debug,
        (false, _) => log::LevelFilter::Trace,
    };
    let inner = env_logger::Builder::new()
        .filter_level(level)
        // splashsurf_lib (`output.surface`) reports each reconstruction's set-up at info.
        .filter_module("splashsurf_lib", level.min(log::LevelFilter::Warn))
        .format_timestamp(None)
        .format_target(false)
        .parse_env("SPRINGSPH_LOG")
        .build();
    let max_level = inner.filter();
    // Only fails if a logger is already set, and none is at this point.
    if log::set_boxed_logger(Box::new(BarLogger { inner, bar })).is_ok() {
        log::set_max_level(max_level);
    }
}

/// A progress bar over the run's simulated time (hidden with `quiet`).
pub fn progress_bar(quiet: bool) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(1000);
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {bar:30} {percent:>3}% {msg} ETA {eta}",
        )
        .expect("a valid template")
        .progress_chars("=> "),
    );
    bar
}

/// Shows one progress report on the bar.
pub fn report(bar: &ProgressBar, prefix: &str, p: &Progress) {
    let done = (p.time / p.duration).clamp(0.0, 1.0);
    bar.set_position((1000.0 * done) as u64);
    bar.set_message(format!(
        "{prefix}t = {:.3}/{:.3} s, {} steps, {:.2e} particle-steps/s",
        p.time, p.duration, p.steps, p.particle_steps_per_s
    ));
}

/// A run sink that hands every output frame's [`Progress`] to a callback.
pub struct ProgressSink<F: FnMut(&Progress) + Send>(pub F);

impl<F: FnMut(&Progress) + Send> springsph_scenes::RunSink for ProgressSink<F> {
    fn frame(
        &mut self,
        run: &springsph_scenes::RunView<'_>,
        _frame: &springsph_scenes::Frame,
    ) -> Result<(), springsph_scenes::SinkError> {
        (self.0)(&run.progress());
        Ok(())
    }
}
