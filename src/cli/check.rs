//! `rrtrace check`: our collision checker as a line-by-line service, so a planner we did not
//! write (OMPL through `integrations/ompl/record_ompl.py`) checks states and motions exactly as
//! our planners do, for every robot, without reimplementing the geometry.

use super::{InputError, EXIT_OK};
use clap::Args;
use rrtrace::collision::MotionChecker;
use rrtrace::map::Map;
use rrtrace::scenario::Scenario;
use rrtrace::space::{State, StateSpace};
use std::io::{BufRead, Write};
use std::path::PathBuf;

/// Arguments of `rrtrace check`.
#[derive(Debug, Args)]
#[command(after_help = "Reads one query a line on standard input and answers each on standard output:\n  \
    {\"state\":[x,y,theta]}            -> {\"valid\":true}\n  \
    {\"from\":[...],\"to\":[...]}        -> {\"valid\":false,\"obstacle\":2,\"contact\":[4.8,5.1]}\n\
    States are the map's robot's configurations; motions are checked with the certified checker.")]
pub struct CheckArgs {
    /// The map whose robot and obstacles to check against.
    #[arg(long)]
    pub map: PathBuf,
}

/// One query.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct Query {
    state: Option<Vec<f64>>,
    from: Option<Vec<f64>>,
    to: Option<Vec<f64>>,
}

/// Runs `check` until standard input ends.
pub fn run(args: &CheckArgs) -> anyhow::Result<u8> {
    let map = Map::load(&args.map)?;
    let scenario = Scenario::certified(&map)?;
    let (stdin, stdout) = (std::io::stdin(), std::io::stdout());
    let (mut input, mut output) = (stdin.lock(), std::io::BufWriter::new(stdout.lock()));
    rrtrace::with_problem!(&scenario, |space, checker| serve(&space, &checker, &mut input, &mut output))?;
    Ok(EXIT_OK)
}

fn configuration<Q: State>(dim: usize, q: &[f64], line: usize, field: &str) -> Result<Q, InputError> {
    if let Some(k) = q.iter().position(|c| !c.is_finite()) {
        return Err(InputError(format!("<stdin>:{line}: field `{field}[{k}]`: not a finite number")));
    }
    Q::from_coords(q).ok_or_else(|| {
        InputError(format!("<stdin>:{line}: field `{field}`: {} coordinates, the robot has {dim}", q.len()))
    })
}

fn serve<Sp: StateSpace, C: MotionChecker<Sp::State>>(
    space: &Sp,
    checker: &C,
    input: &mut impl BufRead,
    output: &mut impl Write,
) -> anyhow::Result<()> {
    let dim = space.dimension();
    let mut text = String::new();
    for line in 1.. {
        text.clear();
        if input.read_line(&mut text)? == 0 {
            return Ok(());
        }
        if text.trim().is_empty() {
            continue;
        }
        let query: Query = serde_json::from_str(&text).map_err(|e| InputError(format!("<stdin>:{line}: {e}")))?;
        let collision = match (&query.state, &query.from, &query.to) {
            (Some(q), None, None) => checker.state_collision(&configuration::<Sp::State>(dim, q, line, "state")?),
            (None, Some(a), Some(b)) => {
                let (a, b) = (configuration(dim, a, line, "from")?, configuration(dim, b, line, "to")?);
                if checker.motion_free(&a, &b) {
                    None
                } else {
                    Some(
                        checker
                            .first_collision(&a, &b)
                            .unwrap_or(rrtrace::collision::Collision { obstacle: None, contact: None }),
                    )
                }
            }
            _ => {
                return Err(InputError(format!(
                    "<stdin>:{line}: a query is {{\"state\":[...]}} or {{\"from\":[...],\"to\":[...]}}"
                ))
                .into())
            }
        };
        let answer = match collision {
            None => serde_json::json!({ "valid": true }),
            Some(c) => serde_json::json!({ "valid": false, "obstacle": c.obstacle, "contact": c.contact }),
        };
        writeln!(output, "{answer}")?;
        output.flush()?; // the asker waits for each answer
    }
    Ok(())
}
