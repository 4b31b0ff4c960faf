//! The `rrtrace` command line. `main.rs` only calls [`main_exit_code`]; exit codes are
//! decided here, in one place.

mod analyze;
mod bench;
mod check;
mod compare;
mod html;
mod inspect;
mod output;
mod perf;
mod perf_arm;
mod picture;
mod plan;
mod record;
mod replan;
mod scen;
mod sweep;
mod tradeoffs;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Exit code: solved / success.
pub const EXIT_OK: u8 = 0;
/// Exit code: any other failure (I/O, internal).
pub const EXIT_FAILURE: u8 = 1;
/// Exit code: bad command line or bad input (map, parameters).
pub const EXIT_BAD_INPUT: u8 = 2;
/// Exit code: no solution within the budget (recordings still written).
pub const EXIT_NO_SOLUTION: u8 = 3;
/// `plan` with an edge check that is not certified: the path found collides under the
/// certified check (outcome `path_collides`; recordings are still written).
pub const EXIT_PATH_COLLIDES: u8 = 4;
/// Exit code: stopped by SIGINT or SIGTERM (128 + SIGINT); the recordings were completed.
pub const EXIT_INTERRUPTED: u8 = 130;
/// Exit code when stdout was closed early (`rrtrace ... | head`): what a Unix tool killed by
/// SIGPIPE reports (128 + 13).
pub const EXIT_STDOUT_CLOSED: i32 = 141;

/// `rrtrace ... | head`: once stdout is closed, the next print ends the process quietly with
/// [`EXIT_STDOUT_CLOSED`], as a Unix tool's SIGPIPE would, instead of a panic message (Rust
/// ignores SIGPIPE, so `println!` panics on a closed pipe). Recordings being written stay as
/// `NAME.partial`, readable up to their last complete chunk, as after any kill.
fn quiet_on_closed_stdout() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let payload = info.payload();
        let message = payload
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| payload.downcast_ref::<&str>().copied())
            .unwrap_or("");
        // EPIPE is error 32 (Linux, macOS); the OS's own wording may be translated.
        if message.starts_with("failed printing to stdout") && message.contains("os error 32") {
            std::process::exit(EXIT_STDOUT_CLOSED);
        }
        default(info)
    }));
}

/// Sampling-based motion planners, fully instrumented: every step recorded to MCAP and Rerun .rrd.
#[derive(Debug, Parser)]
#[command(name = "rrtrace", version, about, long_about = None, after_help = EXIT_CODES_HELP)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

const EXIT_CODES_HELP: &str = "Exit codes:\n  0  solved (or success; diff: identical; verify: reproduced)\n  1  any other failure (I/O, internal; diff: different; verify: not reproduced)\n  2  bad command line or input (map file, parameters)\n  3  no solution within the budget (recordings are still written)\n  4  plan: the path found collides under the certified check (the run's own edge check was discrete or derived; outcome `path_collides`, recordings are still written)\n  130  interrupted (SIGINT/SIGTERM): the run stopped at the next iteration and its recordings were completed; a second signal exits at once\n  141  stdout was closed early (`rrtrace ... | head`): the output stops there, quietly";

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Plan on a map and record every step.
    Plan(plan::PlanArgs),
    /// Run a planner over a seed range and a parameter grid; summary statistics.
    Bench(bench::BenchArgs),
    /// Show a recording's inputs, outcome and event counts; one iteration; one node's life.
    Inspect(inspect::InspectArgs),
    /// Why some seeds fail: two groups of recordings side by side (by default one set split
    /// by outcome): where the trees went, what stopped them, how close they came.
    Compare(compare::CompareArgs),
    /// Compare two recordings event by event (exit 0 identical, 1 different).
    Diff(inspect::DiffArgs),
    /// Re-run a recording from its embedded inputs and compare (exit 0 reproduced, 1 not).
    Verify(inspect::VerifyArgs),
    /// Write the Rerun .rrd view of an MCAP recording, an MCAP copy, or its JSON Lines events.
    Convert(inspect::ConvertArgs),
    /// Record a JSON Lines event stream (any planner's) as validated MCAP and .rrd files.
    Record(record::RecordArgs),
    /// Draw the world and the tree at one iteration (PNG or SVG).
    Render(picture::RenderArgs),
    /// Draw the tree's growth as an animated GIF.
    Animate(picture::AnimateArgs),
    /// Write a recording as one self-contained web page (scrubber, layers, node inspector).
    Html(html::HtmlArgs),
    /// Answer collision queries for a map's robot, one JSON line each (for outside planners).
    Check(check::CheckArgs),
    /// Measure a recording: Voronoi bias, a region (narrow passage).
    Analyze(analyze::AnalyzeArgs),
    /// Follow a path among moving obstacles and replan on a cycle (RRT family or LPA*).
    Replan(replan::ReplanArgs),
    /// Run every problem of a MovingAI scenario file: success, length, ratio to optimal.
    Scen(scen::ScenArgs),
    /// Success rate against corridor width over a generated map family (narrow passages).
    Sweep(sweep::SweepArgs),
    /// The tutorial's trade-offs table, measured: every planner on the given maps.
    Tradeoffs(tradeoffs::TradeoffsArgs),
}

/// SIGINT / SIGTERM: the first asks the running planner to stop at its next iteration (its
/// files are then completed); the second exits at once.
fn install_interrupt_handler() {
    let installed = ctrlc::set_handler(|| {
        if rrtrace::interrupt::requested() {
            eprintln!("\nsecond interrupt: exiting at once (files being written are left as NAME.partial)");
            std::process::exit(i32::from(EXIT_INTERRUPTED));
        }
        rrtrace::interrupt::request();
        eprintln!("\ninterrupt: stopping at the next iteration and finishing the recordings (again to exit at once)");
    });
    if let Err(e) = installed {
        eprintln!("warning: cannot handle Ctrl-C ({e}): an interrupt will leave NAME.partial files");
    }
}

/// An error that is the user's input, not ours: exit code 2.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct InputError(pub String);

fn is_input_error(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.is::<InputError>()
            || c.is::<rrtrace::map::MapError>()
            || c.is::<rrtrace::planner::ParamError>()
            || c.is::<rrtrace::scenario::ScenarioError>()
            || c.is::<rrtrace::read::ReadError>()
            || c.downcast_ref::<rrtrace::bench::GridError>()
                .is_some_and(|g| matches!(g, rrtrace::bench::GridError::Param(_)))
            || c.downcast_ref::<rrtrace::render::RenderError>()
                .is_some_and(|r| matches!(r, rrtrace::render::RenderError::Format { .. }))
    })
}

/// Whether `e` is a write to a pipe whose reader has gone (EPIPE), however it was wrapped.
fn is_closed_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| c.downcast_ref::<std::io::Error>().is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe))
        || format!("{e:#}").contains("(os error 32)")
}

/// Parses arguments, runs the command and maps the result to an exit code.
pub fn main_exit_code() -> ExitCode {
    quiet_on_closed_stdout();
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return ExitCode::from(if e.use_stderr() { EXIT_BAD_INPUT } else { EXIT_OK });
        }
    };
    if matches!(
        cli.command,
        Command::Plan(_)
            | Command::Replan(_)
            | Command::Bench(_)
            | Command::Sweep(_)
            | Command::Scen(_)
            | Command::Tradeoffs(_)
    ) {
        install_interrupt_handler();
    }
    let result = match cli.command {
        Command::Plan(args) => plan::run(&args),
        Command::Bench(args) => bench::run(&args),
        Command::Inspect(args) => inspect::inspect(&args),
        Command::Compare(args) => compare::run(&args),
        Command::Diff(args) => inspect::run_diff(&args),
        Command::Verify(args) => inspect::run_verify(&args),
        Command::Convert(args) => inspect::run_convert(&args),
        Command::Record(args) => record::run(&args),
        Command::Render(args) => picture::run_render(&args),
        Command::Animate(args) => picture::run_animate(&args),
        Command::Html(args) => html::run(&args),
        Command::Check(args) => check::run(&args),
        Command::Analyze(args) => match &args.what {
            analyze::AnalyzeCommand::Voronoi(a) => analyze::run_voronoi(a),
            analyze::AnalyzeCommand::Region(a) => analyze::run_region(a),
            analyze::AnalyzeCommand::Edges(a) => analyze::run_edges(a),
        },
        Command::Sweep(args) => sweep::run(&args),
        Command::Scen(args) => scen::run(&args),
        Command::Replan(args) => replan::run(&args),
        Command::Tradeoffs(args) => tradeoffs::run(&args),
    };
    match result {
        Ok(code) => ExitCode::from(code),
        // Streaming to a closed pipe (`convert --events - | head`): stop quietly, as a print would.
        Err(e) if is_closed_pipe(&e) => ExitCode::from(EXIT_STDOUT_CLOSED as u8),
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(if is_input_error(&e) { EXIT_BAD_INPUT } else { EXIT_FAILURE })
        }
    }
}
