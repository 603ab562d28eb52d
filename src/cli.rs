//! The `rollgen` command line, as a library function ([`main`]) so that the tests run it in
//! process: the same parsing, the same messages, the same exit status as the binary.

use clap::{Parser, Subcommand, ValueEnum};
use rollgen_derive::report::{self, Format};
use std::io::Write;
use std::path::{Path, PathBuf};

#[derive(Parser)]
#[command(
    name = "rollgen",
    version,
    about = "Equations of motion of rolling robots, derived from model specs",
    long_about = "rollgen reads a model spec (model-specs/*.toml: parameters, coordinates, frames, bodies,\n\
rolling constraints, gravity, inputs, friction), derives the constrained equations of motion\n\
M̄(q) q̈₂ + N̄(q, q̇₂) = B̄ u by the constrained Lagrangian method with elimination of the\n\
multipliers through q̇ = C(q) q̇₂, and prints them for review.\n\n\
Examples:\n  rollgen derive model-specs/disk_ground.toml\n  rollgen derive model-specs/disk_ground.toml --format latex\n  rollgen derive model-specs/disk_ground.toml --format json --stats\n  rollgen derive model-specs/disk_ground.toml --format sympy > disk_ground.py\n  rollgen reproduce --out out"
)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Clone, Copy, ValueEnum)]
enum OutFormat {
    /// The report: every intermediate (T, V, A(q), C(q), M̄, N̄ collected, B̄, R), as text.
    Text,
    /// A standalone LaTeX document (`article` + `amsmath`; `pdflatex FILE.tex` builds it)
    /// with the equations and the spec's linear models, long sums broken into lines.
    Latex,
    /// The report as JSON (expressions in rollgen's text syntax).
    Json,
    /// A Python module that builds the matrices with SymPy (`python3 FILE` runs it as is).
    Sympy,
    /// A MATLAB script that builds the matrices with the Symbolic Math Toolbox (Octave:
    /// `pkg load symbolic`).
    Matlab,
}

#[derive(Clone, Copy, PartialEq, ValueEnum)]
enum LinearFormat {
    Text,
    Json,
    /// A MATLAB script: the numeric A, B, C, D of every linear model and its `ss` object with
    /// the state, input and output names (Octave: `pkg load control`).
    Matlab,
}

#[derive(Subcommand)]
enum Cmd {
    /// Derive the equations of motion of one spec and print every intermediate
    /// (energies, A(q), C(q), M̄, N̄ collected by velocity products, B̄).
    ///
    /// A model too large for expanded normal forms (a multibody vehicle such as
    /// model-specs/bicycle_whipple.toml) is derived in the DAG form and printed as the
    /// straight-line program after common-subexpression elimination, with operation counts
    /// (`form: dag` in the report; see model-specs/README.md, Large multibody models).
    ///
    /// Examples:
    ///   rollgen derive model-specs/disk_ground.toml
    ///   rollgen derive model-specs/disk_ground.toml --format latex
    ///   rollgen derive model-specs/bicycle_whipple.toml --format json --stats
    ///   rollgen derive model-specs/twip.toml --format sympy > twip.py
    #[command(verbatim_doc_comment)]
    Derive {
        /// The model spec file (TOML).
        spec: PathBuf,
        /// Output format.
        #[arg(long, value_enum, default_value = "text")]
        format: OutFormat,
        /// Also print operation counts of the reduced equations before and after CSE.
        #[arg(long)]
        stats: bool,
    },
    /// Compare the published forms in model-specs/published/ with the derived equations.
    ///
    /// Each item is `match` (must equal the derivation), `erratum` (must differ, with
    /// evidence and a corrected form) or `garbled` (unreadable source; our reading is shown).
    /// Prints a table and the line `published: N match, E errata, G garbled, F failed`;
    /// exits non-zero when F > 0.
    ///
    /// Examples:
    ///   rollgen check
    ///   rollgen check --specs model-specs --errata docs/errata.md
    #[command(verbatim_doc_comment)]
    Check {
        /// Directory of model specs (published forms are in its published/ subdirectory).
        #[arg(long, default_value = "model-specs")]
        specs: PathBuf,
        /// Also write the errata and garbled items as markdown to this file (docs/errata.md).
        #[arg(long)]
        errata: Option<PathBuf>,
    },
    /// Linearise a spec about its [operating_point]: symbolic A, B, E, C, D of every
    /// [linear.NAME] (entries are rational functions of the parameters in lowest terms),
    /// and their values at the spec's parameters.
    ///
    /// The state is the deviation from the steady motion; a kept state must not depend on
    /// the dropped ones (checked exactly).
    ///
    /// Examples:
    ///   rollgen linearize model-specs/gyrover_system1.toml
    ///   rollgen linearize model-specs/twip.toml --format matlab > twip_linear.m
    #[command(verbatim_doc_comment)]
    Linearize {
        /// The model spec file (TOML) with [operating_point] and [linear.NAME] sections.
        spec: PathBuf,
        /// Print JSON instead of text (the same as --format json).
        #[arg(long, conflicts_with = "format")]
        json: bool,
        /// Output format: text, json, or matlab (a script of the numeric models as `ss`).
        #[arg(long, value_enum, default_value = "text")]
        format: LinearFormat,
        /// Parameter values for the numeric part: NAME=VALUE,... (others: spec defaults).
        #[arg(long, value_name = "NAME=VALUE,...")]
        params: Option<String>,
    },
    /// Analyse the linear models of a spec: characteristic polynomial, controllability and
    /// observability matrices and determinants, transfer functions, zeros (flagging
    /// right-half-plane zeros), the closed-loop polynomial for gains k1..kn, the [steady.NAME]
    /// relations; eigenvalues and stability at the parameter values.
    ///
    /// Examples:
    ///   rollgen analyze model-specs/gyrover_system1.toml
    ///   rollgen analyze model-specs/disk_ground.toml --sweep Omega0=0..10
    ///   rollgen analyze model-specs/gyrover_system2.toml --poles=-2,-3,-4,-5 --lqr
    ///   rollgen analyze model-specs/disk_ground.toml --sweep Omega0=0..10 --plots figs
    #[command(verbatim_doc_comment)]
    Analyze {
        /// The model spec file (TOML) with [operating_point] and [linear.NAME] sections.
        spec: PathBuf,
        /// Print JSON instead of text: every number the text prints (a DAG-form model's
        /// numeric analyses under "numeric"; symbolic fields it has no exact value of are null).
        #[arg(long)]
        json: bool,
        /// Parameter values: NAME=VALUE,... (others: spec defaults).
        #[arg(long, value_name = "NAME=VALUE,...")]
        params: Option<String>,
        /// Stability versus a parameter: eigenvalues of A over LO..HI, the values where the
        /// stability changes and where two real eigenvalues meet and become a complex pair
        /// (or the reverse), located by bisection to 1e-12 relative.
        #[arg(long, value_name = "PARAM=LO..HI")]
        sweep: Option<String>,
        /// Number of grid points of the sweep.
        #[arg(long, default_value_t = 201)]
        points: usize,
        /// Write figures of every linear model into DIR (SVG and PNG): the Bode plot and the
        /// step response of each input–output pair, the pole–zero map, and with --sweep the
        /// root locus over the swept parameter. E.g. --plots figs.
        #[arg(long, value_name = "DIR")]
        plots: Option<PathBuf>,
        /// Write DIR/index.html: the linear models typeset (KaTeX, bundled: it opens from the
        /// file system), the analysis, and the plots of --plots, into DIR. E.g. --html page.
        #[arg(long, value_name = "DIR", conflicts_with = "plots")]
        html: Option<PathBuf>,
        /// Sweep even when the sweep is estimated to take over 60 s (MAX_WALL_SECONDS).
        #[arg(long)]
        allow_long: bool,
        /// Pole placement (one-input models): desired poles, e.g. -2,-3,-1+2i,-1-2i.
        #[arg(long, value_name = "P1,P2,...", allow_hyphen_values = true)]
        poles: Option<String>,
        /// LQR with Q = I and R = I (or --q-diag / --r-diag); prints K and the Riccati residual.
        #[arg(long)]
        lqr: bool,
        /// LQR state weights: the diagonal of Q, one per state (≥ 0); implies --lqr.
        #[arg(long, value_name = "Q1,Q2,...", allow_hyphen_values = true)]
        q_diag: Option<String>,
        /// LQR input weights: the diagonal of R, one per input (> 0); implies --lqr.
        #[arg(long, value_name = "R1,...", allow_hyphen_values = true)]
        r_diag: Option<String>,
    },
    /// Evaluate M̄, N̄ and B̄ of a spec numerically at a point, for checking a model against
    /// another tool. Parameters not given take their spec values; state names not given are 0.
    ///
    /// Example:
    ///   rollgen eval model-specs/disk_ground.toml --params m=2 --state beta=1.2,alphad=0.3,gammad=5
    #[command(verbatim_doc_comment)]
    Eval {
        /// The model spec file (TOML).
        spec: PathBuf,
        /// Parameter values: NAME=VALUE,...
        #[arg(long, value_name = "NAME=VALUE,...")]
        params: Option<String>,
        /// Coordinates, rates and inputs: NAME=VALUE,... (e.g. beta=1.2,betad=0.1)
        #[arg(long, value_name = "NAME=VALUE,...", allow_hyphen_values = true)]
        state: Option<String>,
        /// Print JSON: {"Mbar": [[..]], "Nbar": [..], "Bbar": [[..]]}.
        #[arg(long)]
        json: bool,
    },
    /// Run a scenario on the spec's nonlinear model (or one of its linear models) and write
    /// its time histories (NAME.csv) and figures (SVG and PNG) into DIR.
    ///
    /// A scenario names a spec, parameter overrides, the initial state, controllers (state
    /// feedback designed on the spec's linear models by LQR, pole placement, backstepping or
    /// sliding mode, or output feedback with integral and switching terms), sensors (noise,
    /// complementary filters), the duration, stop conditions and plots; the format is in
    /// model-specs/scenarios/README.md.
    ///
    /// Any spec simulates, wherever it is: the nonlinear model runs on the code compiled into
    /// this binary when the spec's fingerprint (a hash of its derived equations) equals the
    /// compiled module's, and otherwise on the same generated code built at run time (native
    /// code from the JIT, or the instruction tape), which is said in one line. A linear plant
    /// ([scenario] linear = "NAME") needs no generated code at all.
    ///
    /// Files go into DIR only; a file there that rollgen did not write is not overwritten
    /// without --force.
    ///
    /// Example:
    ///   rollgen simulate model-specs/scenarios/incline_state_feedback.toml --out out
    #[command(verbatim_doc_comment)]
    Simulate {
        /// The scenario file (TOML).
        scenario: PathBuf,
        /// The output folder (created if missing).
        #[arg(long)]
        out: PathBuf,
        /// Overwrite files in DIR that rollgen did not write.
        #[arg(long)]
        force: bool,
        /// Write even when the outputs are estimated above 200 MB (MAX_OUTPUT_BYTES).
        #[arg(long)]
        allow_large: bool,
        /// Run even when the run is estimated to take over 60 s (MAX_WALL_SECONDS).
        #[arg(long)]
        allow_long: bool,
    },
    /// Show a spec in 3-D in DIR/index.html: the model at its operating point ([operating_point]
    /// at; a dependent coordinate it does not give put on the configuration constraints, any
    /// other at 0), every frame's axes drawn (x red, y green,
    /// z blue) with its name, each body as its rolling disk or sphere or its inertia ellipsoid,
    /// the ground z = 0 of O turned so that gravity points down (an incline shows at its
    /// angle) and the rolling contacts. A frame with a wrong sign, a chassis below its axle or
    /// a wheel standing the wrong way shows at a glance; a contact point off the ground is
    /// said under the scene. With --scenario, the scenario is run and its run animated (play,
    /// pause, scrub, speed). The page opens from the file system (three.js is bundled).
    ///
    /// Examples:
    ///   rollgen view model-specs/bicycle_whipple.toml --out view/bicycle
    ///   rollgen view model-specs/gyrover_system2.toml --out view/gyrover
    ///   rollgen view --scenario model-specs/scenarios/bicycle_5ms.toml --out view/bicycle_5ms
    #[command(verbatim_doc_comment)]
    View {
        /// The spec file (TOML).
        #[arg(required_unless_present = "scenario", conflicts_with = "scenario")]
        spec: Option<PathBuf>,
        /// A scenario file instead: run it and animate the run.
        #[arg(long)]
        scenario: Option<PathBuf>,
        /// The output folder (created if missing).
        #[arg(long)]
        out: PathBuf,
        /// Overwrite files in DIR that rollgen did not write.
        #[arg(long)]
        force: bool,
    },
    /// Run a parameter study: a base scenario over a list of cases, in parallel, extracting
    /// spectral peaks (FFT, Hann window), final values, step-response measures, closed forms
    /// and linear-model frequencies per case; writes CSV, a markdown table (with published
    /// values beside) and plots into DIR. The format is in model-specs/studies/README.md.
    ///
    /// With --shard K/N only the K-th of N interleaved slices of the cases runs (case i,
    /// counted from 0 in the file's order, is in shard i mod N + 1), and DIR receives the
    /// shard's results and manifest for `rollgen study-merge` (see model-specs/studies/README.md).
    ///
    /// Examples:
    ///   rollgen study model-specs/studies/radius_ratio.toml --out out
    ///   rollgen study model-specs/studies/radius_ratio.toml --shard 2/4 --out out/shard2
    #[command(verbatim_doc_comment)]
    Study {
        /// The study file (TOML).
        study: PathBuf,
        /// The output folder (created if missing).
        #[arg(long)]
        out: PathBuf,
        /// Run only shard K of N (1 ≤ K ≤ N): the cases i (from 0) with i mod N = K − 1;
        /// writes NAME.shard.json, NAME.shard-cases.json and NAME.csv for study-merge.
        #[arg(long, value_name = "K/N")]
        shard: Option<crate::study::shard::Shard>,
        /// Overwrite files in DIR that rollgen did not write.
        #[arg(long)]
        force: bool,
        /// Write even when the outputs are estimated above 200 MB (MAX_OUTPUT_BYTES).
        #[arg(long)]
        allow_large: bool,
        /// Run even when the run is estimated to take over 60 s (MAX_WALL_SECONDS).
        #[arg(long)]
        allow_long: bool,
    },
    /// Merge the shards of a study (the --out folders of `rollgen study FILE --shard K/N`,
    /// K = 1..N, in any order) into the outputs `rollgen study FILE --out DIR` writes, byte
    /// for byte, and print its table. Refused unless every shard ran the same study (the
    /// fingerprint of the study, scenario and spec files' contents), with the same N, each K
    /// once, and the study file (read again from the path the shards record) is unchanged.
    ///
    /// Examples:
    ///   rollgen study model-specs/studies/radius_ratio.toml --shard 1/2 --out out/shard1
    ///   rollgen study model-specs/studies/radius_ratio.toml --shard 2/2 --out out/shard2
    ///   rollgen study-merge out/shard1 out/shard2 --out out
    #[command(verbatim_doc_comment)]
    StudyMerge {
        /// The shards' folders, one per K.
        #[arg(required = true, value_name = "SHARD_DIR")]
        shards: Vec<PathBuf>,
        /// The output folder (created if missing).
        #[arg(long)]
        out: PathBuf,
        /// Overwrite files in DIR that rollgen did not write.
        #[arg(long)]
        force: bool,
        /// Write even when the outputs are estimated above 200 MB (MAX_OUTPUT_BYTES).
        #[arg(long)]
        allow_large: bool,
    },
    /// The main job: derive every spec, check the published forms, run every scenario and
    /// study, and write the report (DIR/report.md), the errata and every figure into DIR.
    ///
    /// Run it from rollgen's repository (or pass --specs). Example:
    ///   rollgen reproduce --out out
    #[command(verbatim_doc_comment)]
    Reproduce {
        /// The output folder (created if missing).
        #[arg(long)]
        out: PathBuf,
        /// Directory of model specs (with published/, scenarios/ and studies/).
        #[arg(long, default_value = "model-specs")]
        specs: PathBuf,
        /// Overwrite files in DIR that rollgen did not write.
        #[arg(long)]
        force: bool,
        /// Write even when the outputs are estimated above 200 MB (MAX_OUTPUT_BYTES).
        #[arg(long)]
        allow_large: bool,
        /// Run even when the run is estimated to take over 60 s (MAX_WALL_SECONDS).
        #[arg(long)]
        allow_long: bool,
    },
    /// Check a spec's derived equations by independent numeric paths, wherever the spec is:
    /// M̄ symmetric positive definite and = CᵀMC, A C = 0, N̄ against finite differences of the
    /// Lagrangian, energy conserved in an unforced frictionless run, the runtime-compiled model
    /// and the tape against the expression evaluator at 1,000 states, each linear model against
    /// finite differences of the nonlinear equations, and the operating point an equilibrium.
    ///
    /// Prints a table of the checks with their worst errors; exits 1 when one fails.
    /// Example:
    ///   rollgen verify model-specs/disk_ground.toml
    #[command(verbatim_doc_comment)]
    Verify {
        /// The model spec file (TOML).
        spec: PathBuf,
    },
    /// Find a steady motion: the shape (lean, steer, pitch) constant, the cyclic coordinates
    /// (positions, heading, wheel angles: those absent from M̄, N̄ and B̄) turning at constant
    /// rates, the dependent coordinates on their configuration constraints.
    ///
    /// The variables are the shape coordinates, the cyclic rates, the inputs and (with
    /// --guess) parameters; --fix holds some, the rest are solved by Newton's method with
    /// the exact symbolic Jacobian (damped when a full step does not lower the residual).
    /// The equations are F = B̄u + R − N̄ = 0 and the configuration constraints, less the rows
    /// every steady motion satisfies (the disk's heading and spin equations); their count
    /// must equal the unknowns'. Prints every value, the residual, and the linearisation
    /// about the motion (the shape coordinates and the rates) with its eigenvalues and
    /// stability; zero eigenvalues are the directions along the family of steady motions.
    ///
    /// Examples:
    ///   rollgen steady model-specs/disk_ground.toml --fix beta=1.2,gammad=15
    ///   rollgen steady model-specs/bicycle_whipple.toml --fix delta=0.02,T_phi=0,T_delta=0 --guess phi=0.05,thetaRd=-20
    ///
    /// With --continue NAME=FROM..TO the family through the motion at NAME = FROM is traced
    /// by pseudo-arclength continuation (through folds) until NAME leaves the range, with its
    /// stability, and its events located to 1e-10 on their own conditions: folds, Hopf
    /// points, real eigenvalues crossing zero, and real pairs meeting to become complex.
    /// With --out DIR the branch is written as CSV with its bifurcation diagram (stable
    /// solid, unstable dashed, events marked).
    ///   rollgen steady model-specs/bicycle_whipple.toml --fix T_phi=0,T_delta=0 --continue thetaRd=-0.5..-33.3 --out out
    ///   rollgen steady model-specs/disk_ground.toml --fix beta=1.2 --continue gammad=15..2 --out out
    #[command(verbatim_doc_comment)]
    Steady {
        /// The model spec file (TOML).
        spec: PathBuf,
        /// Variables held at these values: NAME=VALUE,... (constant expressions such as pi/3).
        #[arg(long, value_name = "NAME=VALUE,...")]
        fix: Option<String>,
        /// Start values of unknowns (default: the operating point); a parameter named here is
        /// solved for.
        #[arg(long, value_name = "NAME=VALUE,...")]
        guess: Option<String>,
        /// Print JSON: {"values", "residual", "eigenvalues", "stable", …}; with --continue,
        /// {"variable", "points", "events"}.
        #[arg(long)]
        json: bool,
        /// Trace the family over NAME from FROM to TO (either direction).
        #[arg(long = "continue", value_name = "NAME=FROM..TO")]
        continue_: Option<String>,
        /// With --continue: write the branch (CSV) and its bifurcation diagram here.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Overwrite files in DIR that rollgen did not write.
        #[arg(long)]
        force: bool,
    },
    /// Export a spec as an FMU (FMI 3.0, Model Exchange and Co-Simulation): DIR/NAME.fmu.
    ///
    /// The parameters are tunable parameters with their units and descriptions, the
    /// integrated state the continuous states (`der(x)` their derivatives), the spec's inputs
    /// inputs, and the inputs applied and the spec's `[linear.*]` outputs outputs. Without
    /// --scenario the model starts at its operating point with the importer's inputs; with
    /// it, the scenario's controllers, actuators and `[[stop]]`s are inside the FMU, its
    /// initial state the start values and its integrator Co-Simulation's, and the inputs are
    /// added to the controllers' commands. A changed parameter designs the controllers again
    /// at it, as a study's case does.
    ///
    /// No compiler runs: the FMU carries the generic runtime library (build it once with
    /// `cargo build --release -p rollgen-fmu`; it is looked for beside this executable or at
    /// ROLLGEN_FMU_LIBRARY) and the spec, which the library derives when instantiated.
    ///
    /// Examples:
    ///   rollgen fmu model-specs/disk_ground.toml --out fmus
    ///   rollgen fmu model-specs/gyrover_system2.toml --scenario model-specs/scenarios/incline_state_feedback.toml --out fmus
    ///   python -c "import fmpy; print(fmpy.simulate_fmu('fmus/disk_ground.fmu', output=['beta']))"
    #[command(verbatim_doc_comment)]
    Fmu {
        /// The model spec file (TOML).
        spec: PathBuf,
        /// The output folder (created if missing).
        #[arg(long)]
        out: PathBuf,
        /// A scenario of this spec whose controllers, initial state and integrator go into
        /// the FMU.
        #[arg(long, value_name = "FILE")]
        scenario: Option<PathBuf>,
        /// The FMI version: 3 (3.0) or 2 (2.0, for Simulink and the tools that read only 2.0).
        #[arg(long, value_name = "3|2", default_value_t = 3)]
        fmi_version: u8,
        /// Overwrite files in DIR that rollgen did not write.
        #[arg(long)]
        force: bool,
    },
    /// Print a shell completion script for rollgen.
    ///
    /// Examples:
    ///   rollgen completions bash > ~/.local/share/bash-completion/completions/rollgen
    ///   rollgen completions zsh > ~/.zfunc/_rollgen
    ///   rollgen completions fish > ~/.config/fish/completions/rollgen.fish
    #[command(verbatim_doc_comment)]
    Completions {
        /// The shell.
        shell: clap_complete::Shell,
    },
}

/// The command line's definition (for its tests: every option documented).
pub fn command() -> clap::Command {
    use clap::CommandFactory;
    Cli::command()
}

/// Write to a stream, ignoring a closed pipe (`rollgen derive … | head`).
macro_rules! put {
    ($dst:expr, $($t:tt)*) => {{
        let _ = write!($dst, $($t)*);
    }};
}
macro_rules! putln {
    ($dst:expr) => {{
        let _ = writeln!($dst);
    }};
    ($dst:expr, $($t:tt)*) => {{
        let _ = writeln!($dst, $($t)*);
    }};
}

/// Where a command writes: its output, its messages and progress.
pub struct Io<'a> {
    pub out: &'a mut dyn Write,
    pub err: &'a mut dyn Write,
    /// Draw progress bars (on a terminal).
    pub progress: bool,
}

/// Run the command line `args` (the program name first); returns the exit status: 0 on
/// success, 1 when the input is wrong or a check fails, 2 for a command-line usage error.
pub fn main(args: impl IntoIterator<Item = std::ffi::OsString>, io: &mut Io) -> i32 {
    let cli = match Cli::try_parse_from(args) {
        Ok(c) => c,
        Err(e) => {
            let text = e.render().to_string();
            let code = e.exit_code();
            if code == 0 {
                let _ = write!(io.out, "{text}");
            } else {
                let _ = write!(io.err, "{text}");
            }
            return code;
        }
    };
    // Everything a command does with the engine runs under a budget: the derivation and the
    // analysis open their own (tighter) ones, and this one bounds the rest (reports, checks).
    // `reproduce` and `check` run many models, each within its own.
    let result = if matches!(cli.cmd, Cmd::Reproduce { .. } | Cmd::Check { .. }) {
        run(cli, io)
    } else {
        expr::budget::run(expr::budget::Limits::ANALYSIS, || run(cli, io))
            .unwrap_or_else(|ex| Err(format!("error: the command stopped: {ex}")))
    };
    match result {
        Ok(()) => 0,
        Err(msg) => {
            let _ = write!(io.err, "{msg}");
            if !msg.ends_with('\n') {
                let _ = writeln!(io.err);
            }
            1
        }
    }
}

/// A progress bar on a terminal, hidden elsewhere.
fn bar(io: &Io, len: u64) -> indicatif::ProgressBar {
    if io.progress {
        indicatif::ProgressBar::new(len)
    } else {
        indicatif::ProgressBar::hidden()
    }
}

/// Run the parsed command: every subcommand's body is a function of its own.
fn run(cli: Cli, io: &mut Io) -> Result<(), String> {
    match cli.cmd {
        Cmd::Derive { spec, format, stats } => derive(&spec, format, stats, io),
        Cmd::Reproduce {
            out,
            specs,
            force,
            allow_large,
            allow_long,
        } => reproduce(&out, &specs, force, allow_large, allow_long, io),
        Cmd::Verify { spec } => verify(&spec, io),
        Cmd::Steady {
            spec,
            fix,
            guess,
            json,
            continue_,
            out,
            force,
        } => steady(&spec, fix, guess, json, continue_, out, force, io),
        Cmd::Fmu {
            spec,
            out,
            scenario,
            fmi_version,
            force,
        } => fmu(&spec, &out, scenario.as_deref(), fmi_version, force, io),
        Cmd::Completions { shell } => completions(shell, io),
        cmd @ (Cmd::Study { .. } | Cmd::StudyMerge { .. }) => study_command(cmd, io),
        Cmd::Simulate {
            scenario,
            out,
            force,
            allow_large,
            allow_long,
        } => simulate(&scenario, &out, force, allow_large, allow_long, io),
        Cmd::View {
            spec,
            scenario,
            out,
            force,
        } => view(spec.as_deref(), scenario.as_deref(), &out, force, io),
        Cmd::Eval {
            spec,
            params,
            state,
            json,
        } => eval(&spec, params, state, json, io),
        Cmd::Linearize {
            spec,
            json,
            format,
            params,
        } => linearize(&spec, json, format, params, io),
        cmd @ Cmd::Analyze { .. } => analyze(cmd, io),
        Cmd::Check { specs, errata } => check(&specs, errata, io),
    }
}

/// `rollgen analyze`: its options gathered, then [`AnalyzeArgs::run`].
fn analyze(cmd: Cmd, io: &mut Io) -> Result<(), String> {
    let Cmd::Analyze {
        spec,
        json,
        params,
        sweep,
        points,
        plots,
        html,
        allow_long,
        poles,
        lqr,
        q_diag,
        r_diag,
    } = cmd
    else {
        unreachable!("analyze is given the analyze command")
    };
    let args = AnalyzeArgs {
        json,
        params,
        sweep,
        points,
        poles,
        lqr,
        q_diag,
        r_diag,
    };
    args.run(&spec, allow_long, plots.as_deref(), html.as_deref(), io)
}

/// `rollgen derive`: the report of one spec, or a SymPy or MATLAB script.
fn derive(spec: &Path, format: OutFormat, stats: bool, io: &mut Io) -> Result<(), String> {
    let (mut sys, eqs) = rollgen_derive::derive_file(spec).map_err(|d| d.render())?;
    let fmt = match format {
        OutFormat::Text => Format::Text,
        OutFormat::Latex => {
            put!(io.out, "{}", crate::latex_document(&mut sys, &eqs)?);
            return Ok(());
        }
        OutFormat::Json => Format::Json,
        OutFormat::Sympy => {
            put!(io.out, "{}", rollgen_derive::script::sympy(&sys, &eqs));
            return Ok(());
        }
        OutFormat::Matlab => {
            put!(io.out, "{}", rollgen_derive::script::matlab(&sys, &eqs));
            return Ok(());
        }
    };
    put!(io.out, "{}", report::report(&mut sys, &eqs, fmt));
    if stats {
        put!(io.out, "{}", report::stats(&sys, &eqs));
    }
    Ok(())
}

/// `rollgen verify`: the numeric checks of one spec, an error when one fails.
fn verify(spec: &Path, io: &mut Io) -> Result<(), String> {
    let checks = crate::verify::verify(spec, None)?;
    put!(
        io.out,
        "{}",
        crate::verify::table(&spec.display().to_string(), &checks)
    );
    if checks.iter().any(|c| !c.passed()) {
        return Err(format!("{}: some checks failed", spec.display()));
    }
    Ok(())
}

/// `rollgen fmu`: export one spec as an FMU and print what it holds.
fn fmu(
    spec: &Path,
    out: &Path,
    scenario: Option<&Path>,
    fmi_version: u8,
    force: bool,
    io: &mut Io,
) -> Result<(), String> {
    let lib = crate::fmu::export::library()?;
    let mut dir = crate::output::OutDir::open(out, force)?;
    let e = crate::fmu::export(spec, scenario, &mut dir, &lib, fmi_version)?;
    putln!(
        io.out,
        "{}: FMI {fmi_version}.0 (Model Exchange, Co-Simulation), {} variables ({} parameters, {} continuous states), {} bytes, token {}",
        e.path.display(),
        e.variables,
        e.parameters,
        e.states,
        e.bytes,
        e.token
    );
    Ok(())
}

/// `rollgen completions`: the shell's completion script.
fn completions(shell: clap_complete::Shell, io: &mut Io) -> Result<(), String> {
    use clap::CommandFactory;
    clap_complete::generate(shell, &mut Cli::command(), "rollgen", io.out);
    Ok(())
}

/// The limits the flags lift, then the output folder.
fn open_out(
    out: &Path,
    force: bool,
    allow_large: bool,
    allow_long: bool,
) -> Result<crate::output::OutDir, String> {
    crate::output::allow_large(allow_large);
    crate::cost::allow_long(allow_long);
    crate::output::OutDir::open(out, force)
}

/// `rollgen study` (the whole study or one shard) and `rollgen study-merge`.
fn study_command(cmd: Cmd, io: &mut Io) -> Result<(), String> {
    match cmd {
        Cmd::Study {
            study: path,
            out,
            shard: Some(shard),
            force,
            allow_large,
            allow_long,
        } => study_shard(&path, shard, &out, force, allow_large, allow_long, io),
        Cmd::Study {
            study: path,
            out,
            shard: None,
            force,
            allow_large,
            allow_long,
        } => study(&path, &out, force, allow_large, allow_long, io),
        Cmd::StudyMerge {
            shards,
            out,
            force,
            allow_large,
        } => study_merge(&shards, &out, force, allow_large, io),
        _ => unreachable!("run passes only the study commands"),
    }
}

/// `rollgen study`: run one parameter study, print its table and write its outputs.
fn study(
    study: &Path,
    out: &Path,
    force: bool,
    allow_large: bool,
    allow_long: bool,
    io: &mut Io,
) -> Result<(), String> {
    let mut dir = open_out(out, force, allow_large, allow_long)?;
    let bar = bar(io, 1);
    bar.set_message(study.display().to_string());
    let r = crate::study::run(study, &|k, n| {
        bar.set_length(n as u64);
        bar.set_position(k as u64);
    })?;
    bar.finish_and_clear();
    print_and_write_study(&r, &mut dir, io)
}

/// A study's table on stdout, then its outputs written, each named.
fn print_and_write_study(
    r: &crate::study::StudyResult,
    dir: &mut crate::output::OutDir,
    io: &mut Io,
) -> Result<(), String> {
    let table = crate::study::markdown(r);
    put!(io.out, "{table}");
    let files = crate::study::write_outputs(r, dir, "")?;
    for f in &files {
        putln!(io.out, "wrote {}", f.display());
    }
    let root = dir.root().to_path_buf();
    let md = crate::study::markdown(r)
        + "\n"
        + &crate::study::summary::report_markdown(r)
        + &figure_links(&files, &root);
    let title = r.file.study.name.get_ref().clone();
    let html = crate::html::report::markdown_page(&title, &md, &|s| dir.caption_of(s).map(str::to_string));
    crate::html::write_assets(dir)?;
    let page = dir.write(&format!("{title}.html"), html.as_bytes())?;
    putln!(io.out, "wrote {}", page.display());
    Ok(())
}

/// `rollgen study --shard K/N`: run one shard of a study and write its results and manifest.
fn study_shard(
    study: &Path,
    shard: crate::study::shard::Shard,
    out: &Path,
    force: bool,
    allow_large: bool,
    allow_long: bool,
    io: &mut Io,
) -> Result<(), String> {
    let mut dir = open_out(out, force, allow_large, allow_long)?;
    let bar = bar(io, 1);
    bar.set_message(format!("{} shard {}/{}", study.display(), shard.k, shard.n));
    let (m, files) = crate::study::shard::run_shard(study, shard, &mut dir, &|k, n| {
        bar.set_length(n as u64);
        bar.set_position(k as u64);
    })?;
    bar.finish_and_clear();
    putln!(
        io.out,
        "study {} shard {}/{}: {} of {} cases, fingerprint {}",
        m.study,
        m.shard,
        m.shards,
        m.indices.len(),
        m.cases,
        m.fingerprint
    );
    for f in files {
        putln!(io.out, "wrote {}", f.display());
    }
    Ok(())
}

/// `rollgen study-merge`: the shards of a study merged, its table printed and its outputs
/// written as `rollgen study` writes them.
fn study_merge(
    shards: &[PathBuf],
    out: &Path,
    force: bool,
    allow_large: bool,
    io: &mut Io,
) -> Result<(), String> {
    let mut dir = open_out(out, force, allow_large, false)?;
    let r = crate::study::shard::merge(shards)?;
    print_and_write_study(&r, &mut dir, io)
}

/// `rollgen view`: the 3-D page of a spec at its operating point, or of a scenario's run.
fn view(
    spec: Option<&Path>,
    scenario: Option<&Path>,
    out: &Path,
    force: bool,
    io: &mut Io,
) -> Result<(), String> {
    let mut dir = open_out(out, force, false, false)?;
    let files = match (spec, scenario) {
        (_, Some(sc)) => crate::scene::view::view_scenario(sc, &mut dir)?,
        (Some(spec), None) => crate::scene::view::view_spec(spec, &mut dir)?,
        (None, None) => return Err("rollgen view: give a spec or --scenario".into()),
    };
    for f in files {
        putln!(io.out, "wrote {}", f.display());
    }
    Ok(())
}

/// `simulate`'s page, `DIR/NAME.html`: the run's section with its figures and 3-D scene.
fn simulate_page(
    sc: &crate::simulate::ScenarioFile,
    run: &crate::simulate::Run,
    files: &[PathBuf],
    scene: Option<&Path>,
    dir: &mut crate::output::OutDir,
) -> Result<PathBuf, String> {
    let name = sc.scenario.name.get_ref();
    let root = dir.root().to_path_buf();
    let md = format!("# {name}\n\n") + &crate::simulate::section::markdown(sc, run, files, &root, scene);
    let html = crate::html::report::markdown_page(name, &md, &|s| dir.caption_of(s).map(str::to_string));
    crate::html::write_assets(dir)?;
    dir.write(&format!("{name}.html"), html.as_bytes())
}

/// `rollgen simulate`: run one scenario, write its outputs and print a summary of the run.
fn simulate(
    scenario: &Path,
    out: &Path,
    force: bool,
    allow_large: bool,
    allow_long: bool,
    io: &mut Io,
) -> Result<(), String> {
    let mut dir = open_out(out, force, allow_large, allow_long)?;
    let bar = bar(io, 1000);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{msg} [{bar:40}] {percent}% ({elapsed})")
            .expect("a valid template")
            .progress_chars("=> "),
    );
    bar.set_message(scenario.display().to_string());
    let (sc, run) = crate::simulate::run(scenario, &mut |f| bar.set_position((f * 1000.0) as u64))?;
    bar.finish_and_clear();
    if let Some(n) = &run.note {
        putln!(io.err, "{n}");
    }
    let mut files = crate::simulate::write_outputs(&sc, &run, &mut dir, "")?;
    let scene = match crate::simulate::section::write_scene(scenario, &sc, &run, &mut dir, "") {
        Ok(p) => Some(p),
        Err(e) => {
            putln!(io.err, "note: no 3-D scene of this run: {e}");
            None
        }
    };
    files.extend(scene.clone());
    files.push(simulate_page(&sc, &run, &files, scene.as_deref(), &mut dir)?);
    putln!(
        io.out,
        "{}: {} to t = {:.3} s in {} steps ({} evaluations)",
        sc.scenario.name.get_ref(),
        run.plant,
        run.t_end,
        run.steps,
        run.evaluations
    );
    if let Some((d, what)) = &run.drift {
        putln!(
            io.out,
            "  configuration drift: max |f| = {d:.1e} over the samples ({what})"
        );
    }
    for g in &run.gains {
        putln!(io.out, "  control: {g}");
    }
    for (n, t) in &run.events {
        putln!(io.out, "  event: {n} at t = {t:.6} s");
    }
    for f in files {
        putln!(io.out, "  wrote {}", f.display());
    }
    Ok(())
}

/// `rollgen eval`: the equations' matrices at one point.
fn eval(
    spec: &Path,
    params: Option<String>,
    state: Option<String>,
    json: bool,
    io: &mut Io,
) -> Result<(), String> {
    let p = crate::args::assignments("--params", params.as_deref())?;
    let st = crate::args::assignments("--state", state.as_deref())?;
    put!(io.out, "{}", crate::eval_model(spec, &p, &st, json)?);
    Ok(())
}

/// `rollgen linearize`: the linear models at the parameter values, as text, JSON or MATLAB.
fn linearize(
    spec: &Path,
    json: bool,
    format: LinearFormat,
    params: Option<String>,
    io: &mut Io,
) -> Result<(), String> {
    let (mut sys, eqs) = rollgen_derive::derive_file(spec).map_err(|d| d.render())?;
    let la = rollgen_derive::linearize(&mut sys, &eqs).map_err(|d| d.render())?;
    let given = crate::args::assignments("--params", params.as_deref())?;
    let b = rollgen_derive::control::bindings(&sys, &given).map_err(|e| format!("--params: {e}"))?;
    let problems = rollgen_derive::linear_report::numeric_problems(&sys, &la, &b);
    if !problems.is_empty() {
        return Err(crate::non_finite_linear(&sys, spec, &given, &problems));
    }
    let lin = la.linearization;
    if format == LinearFormat::Matlab {
        put!(
            io.out,
            "{}",
            rollgen_derive::script::matlab_linear(&mut sys, &lin, &b)?
        );
    } else if json || format == LinearFormat::Json {
        let v = rollgen_derive::linear_report::linearize_json(&sys, &lin, &b);
        putln!(io.out, "{}", serde_json::to_string_pretty(&v).unwrap());
    } else {
        put!(
            io.out,
            "{}",
            rollgen_derive::linear_report::linearize_text(&mut sys, &lin, &b)
        );
    }
    Ok(())
}

/// `rollgen analyze`'s options as written on the command line, before they are parsed.
struct AnalyzeArgs {
    json: bool,
    params: Option<String>,
    sweep: Option<String>,
    points: usize,
    poles: Option<String>,
    lqr: bool,
    q_diag: Option<String>,
    r_diag: Option<String>,
}

impl AnalyzeArgs {
    /// `rollgen analyze`: the analyses of one spec's linear models, with sweeps and designs.
    fn run(
        self,
        spec: &Path,
        allow_long: bool,
        plots: Option<&Path>,
        html: Option<&Path>,
        io: &mut Io,
    ) -> Result<(), String> {
        crate::cost::allow_long(allow_long);
        let opts = self.options()?;
        let text = crate::analyze_with_pages(spec, &opts, html.or(plots), html.is_some())?;
        put!(io.out, "{text}");
        if let Some(d) = html {
            putln!(io.err, "wrote {}", d.join("index.html").display());
        }
        Ok(())
    }

    /// The options parsed, in the order written; the first malformed one is the error.
    fn options(self) -> Result<crate::AnalyzeOptions, String> {
        let AnalyzeArgs {
            json,
            params,
            sweep,
            points,
            poles,
            lqr,
            q_diag,
            r_diag,
        } = self;
        Ok(crate::AnalyzeOptions {
            json,
            params: crate::args::assignments("--params", params.as_deref())?,
            sweep: sweep.as_deref().map(crate::args::sweep).transpose()?,
            points,
            poles: poles
                .as_deref()
                .map(|s| crate::args::complex_numbers("--poles", s))
                .transpose()?,
            lqr: lqr || q_diag.is_some() || r_diag.is_some(),
            q_diag: q_diag
                .as_deref()
                .map(|s| crate::args::numbers("--q-diag", s))
                .transpose()?,
            r_diag: r_diag
                .as_deref()
                .map(|s| crate::args::numbers("--r-diag", s))
                .transpose()?,
        })
    }
}

/// `rollgen check`: every published form against its derivation, optionally the errata file.
fn check(specs: &Path, errata: Option<PathBuf>, io: &mut Io) -> Result<(), String> {
    let outcomes = crate::check_all(specs)?;
    put!(io.out, "{}", check_table(&outcomes));
    let line = rollgen_derive::check::summary(&outcomes);
    putln!(io.out, "{line}");
    if let Some(path) = errata {
        let findings = crate::scenario_findings(specs)?;
        std::fs::write(&path, crate::errata_markdown(&outcomes, &findings)).map_err(|e| e.to_string())?;
        putln!(io.err, "wrote {}", path.display());
    }
    if outcomes.iter().any(|o| o.failure.is_some()) {
        return Err(failed_items(&outcomes));
    }
    Ok(())
}

fn check_table(outcomes: &[rollgen_derive::check::Outcome]) -> String {
    let mut s = String::new();
    for o in outcomes {
        let status = match (o.status, &o.failure, o.reading_agrees) {
            (_, Some(_), _) => "FAILED".to_string(),
            (rollgen_derive::check::Status::Match, None, _) => "match".to_string(),
            (rollgen_derive::check::Status::Erratum, None, _) => "erratum".to_string(),
            (rollgen_derive::check::Status::Garbled, None, Some(true)) => {
                "garbled (reading agrees)".to_string()
            }
            (rollgen_derive::check::Status::Garbled, None, _) => "garbled (reading differs)".to_string(),
        };
        s += &format!("{:<24} {:<28} {:<34} {status}\n", o.model, o.id, o.quantity);
        if let Some(f) = &o.failure {
            s += &format!(
                "    {f}\n    published: {}\n    derived:   {}\n",
                o.published, o.derived
            );
        }
    }
    s
}

/// `rollgen steady`: one steady motion, or with --continue a branch of them.
#[allow(clippy::too_many_arguments)]
fn steady(
    spec: &Path,
    fix: Option<String>,
    guess: Option<String>,
    json: bool,
    continue_: Option<String>,
    out: Option<PathBuf>,
    force: bool,
    io: &mut Io,
) -> Result<(), String> {
    let fix = crate::args::assignments("--fix", fix.as_deref())?;
    let guess = crate::args::assignments("--guess", guess.as_deref())?;
    let (mut sys, eqs) = rollgen_derive::derive_file(&spec).map_err(|d| d.render())?;
    if let Some(c) = continue_ {
        use crate::steady::branch::Outputs;
        let (var, from, to) = crate::args::range("--continue", &c)?;
        let b = crate::steady::branch::trace(&mut sys, &eqs, &fix, &guess, &var, from, to)
            .map_err(|e| format!("{}: error: {e}", spec.display()))?;
        if let Some(dir) = out {
            let mut d = crate::output::OutDir::open(&dir, force)?;
            let stem = format!("{}_{var}_branch", sys.name);
            d.write(&format!("{stem}.csv"), b.csv().as_bytes())?;
            b.figure(&mut d, &stem, &sys.name)?;
        }
        if json {
            putln!(io.out, "{}", b.json());
        } else {
            put!(io.out, "{}", b.text(&sys.name));
        }
        return Ok(());
    }
    if out.is_some() {
        return Err("--out: only with --continue (a single steady motion is printed)".into());
    }
    let st = crate::steady::solve(&mut sys, &eqs, &fix, &guess)
        .map_err(|e| format!("{}: error: {e}", spec.display()))?;
    if json {
        putln!(io.out, "{}", crate::steady::json(&sys.name, &st));
    } else {
        put!(io.out, "{}", crate::steady::text(&sys.name, &st));
    }
    Ok(())
}

/// `rollgen reproduce`: every spec derived and checked, every scenario, study and steady
/// motion run, their outputs written and `report.md` over all of them.
fn reproduce(
    out: &Path,
    specs: &Path,
    force: bool,
    allow_large: bool,
    allow_long: bool,
    io: &mut Io,
) -> Result<(), String> {
    crate::output::allow_large(allow_large);
    crate::cost::allow_long(allow_long);
    if !specs.is_dir() {
        return Err(format!(
            "reproduce: there is no specs folder `{}` here ({}); run it from rollgen's repository, or pass --specs DIR (a folder of model specs with published/, scenarios/ and studies/)",
            specs.display(),
            std::env::current_dir().map_or("?".into(), |d| d.display().to_string())
        ));
    }
    let mut dir = crate::output::OutDir::open(out, force)?;
    let files = crate::toml_files(specs)?;
    let mut md = String::from("# rollgen reproduce\n\nEvery model spec derived, and the published forms checked against the derivation.\n\n");
    md += "## Models\n\n| model | source | coordinates | independent | derive time | ops after CSE |\n|---|---|---|---|---|---|\n";
    let mut sections = String::new();
    let mut linear_rows = String::new();
    let mut models = Vec::new();
    let mut linear_figures = String::new();
    for (k, f) in files.iter().enumerate() {
        putln!(io.err, "[{}/{}] deriving {}", k + 1, files.len(), f.display());
        let (row, section, linear, figures, tex) = reproduce_model(f, &mut dir)?;
        linear_figures += &figures;
        md += &row;
        sections += &section;
        linear_rows += &linear;
        models.push(tex);
    }
    putln!(io.err, "checking published forms");
    let outcomes = crate::check_all(specs)?;
    md += &checks_and_linear_section(&outcomes, &linear_rows);
    md += "## Linear-systems plots\n\nFor every linear model at the spec's parameter values: the Bode plot and the step response of each input–output pair, and the pole–zero map (`rollgen analyze SPEC --plots DIR` draws them, and with `--sweep` the root locus).\n\n";
    md += &linear_figures;
    let findings = crate::scenario_findings(specs)?;
    dir.write(
        "errata.md",
        crate::errata_markdown(&outcomes, &findings).as_bytes(),
    )?;
    md += &reproduce_simulations(specs, out, &mut dir, io)?;
    md += &reproduce_studies(specs, out, &mut dir, io)?;
    putln!(io.err, "steady motions");
    md += &crate::steady::report::section(specs, &mut dir, out)?;
    md += "## Derived equations\n\nTypeset in `index.html`; each model's as a LaTeX document (`pdflatex NAME.tex` builds it) and as text:\n\n";
    md += &sections;
    let report = dir.write("report.md", md.as_bytes())?;
    putln!(io.err, "wrote {}", report.display());
    crate::html::write_assets(&mut dir)?;
    let html = crate::html::report::report_page(&md, &models, &outcomes, &|stem| {
        dir.caption_of(stem).map(str::to_string)
    });
    let index = dir.write("index.html", html.as_bytes())?;
    putln!(io.err, "wrote {}", index.display());
    if outcomes.iter().any(|o| o.failure.is_some()) {
        return Err(failed_items(&outcomes));
    }
    Ok(())
}

/// What `reproduce` keeps of one model: its row of the models table, its line of the
/// equations section, its rows of the linear models table and its typeset equations.
type ModelOutputs = (String, String, String, String, crate::html::report::ModelTex);

/// One spec derived for `reproduce`, its text report, LaTeX document (and linear report)
/// written.
fn reproduce_model(f: &Path, dir: &mut crate::output::OutDir) -> Result<ModelOutputs, String> {
    let t0 = std::time::Instant::now();
    let (mut sys, eqs) = rollgen_derive::derive_file(f).map_err(|d| d.render())?;
    let dt = t0.elapsed();
    let text = report::report(&mut sys, &eqs, Format::Text);
    dir.write(&format!("{}.txt", sys.name), text.as_bytes())?;
    let ops = report::stats_of(&sys, &eqs).cse.total();
    let row = format!(
        "| [{}]({}.txt) | {} | {} | {} | {:.1} ms | {} |\n",
        sys.name,
        sys.name,
        sys.source,
        eqs.coords.len(),
        eqs.independent.len(),
        dt.as_secs_f64() * 1e3,
        ops
    );
    let section = format!(
        "- {}: {} ([{}.tex]({}.tex), [{}.txt]({}.txt))\n",
        sys.name, sys.title, sys.name, sys.name, sys.name, sys.name
    );
    let la = rollgen_derive::analyze(&mut sys, &eqs).map_err(|d| d.render())?;
    let typeset = rollgen_derive::typeset::typeset(&mut sys, &eqs);
    let linear = rollgen_derive::latex_doc::linear_sections(&sys, &la);
    let doc = rollgen_derive::latex_doc::latex_document(&typeset, &linear);
    dir.write(&format!("{}.tex", sys.name), doc.as_bytes())?;
    let (mut linear_rows, mut figures) = (String::new(), String::new());
    if !la.linearization.models.is_empty() || !la.steady.is_empty() || !la.relations.is_empty() {
        (linear_rows, figures) = reproduce_linear(&mut sys, &la, dir)?;
    }
    Ok((
        row,
        section,
        linear_rows,
        figures,
        crate::html::report::ModelTex { typeset, linear },
    ))
}

/// A model's linear report and plots written for `reproduce`: its rows of the linear models
/// table and the markdown of its figures.
fn reproduce_linear(
    sys: &mut rollgen_derive::System,
    la: &rollgen_derive::LinearAnalysis,
    dir: &mut crate::output::OutDir,
) -> Result<(String, String), String> {
    use rollgen_derive::linear_report as lr;
    let mut linear_rows = String::new();
    let b = rollgen_derive::control::bindings(sys, &[])?;
    let mut text = lr::linearize_text(sys, &la.linearization, &b);
    text += "\n";
    text += &lr::analyze_text(sys, la, &b);
    dir.write(&format!("{}.linear.txt", sys.name), text.as_bytes())?;
    for (m, an) in la.linearization.models.iter().zip(&la.analyses) {
        let na = lr::numeric_analysis(sys, an, &b)?;
        let eig: Vec<String> = na.eigenvalues.iter().map(lr::fmt_complex).collect();
        let rhp = na.zeros.iter().any(|z| z.3);
        linear_rows += &format!(
            "| [{}]({}.linear.txt) | {} | {} | {} | {} | {} | {} | {} |\n",
            sys.name,
            sys.name,
            m.name,
            m.state.join(", "),
            eig.join(", "),
            na.stability.name(),
            na.ctrb_det.map_or("—".into(), lr::fmt_num),
            na.obsv_det.map_or("—".into(), lr::fmt_num),
            if rhp { "yes" } else { "no" }
        );
    }
    // Bode, step and pole–zero figures under linear/ (no spec declares a sweep: no root locus).
    let files = crate::linplot::write(sys, la, dir, "linear/", &[], &[])?;
    let mut figures = String::new();
    if !files.is_empty() {
        let root = dir.root().to_path_buf();
        figures = format!("### {}\n\n{}", sys.name, figure_links(&files, &root));
    }
    Ok((linear_rows, figures))
}

/// `reproduce`'s sections on the published forms' checks and on the linear models.
fn checks_and_linear_section(outcomes: &[rollgen_derive::check::Outcome], linear_rows: &str) -> String {
    let mut md = format!(
        "\n## Published versus derived\n\n`{}`\n\n```text\n{}```\n\n",
        rollgen_derive::check::summary(outcomes),
        check_table(outcomes)
    );
    md += "The errata, with their evidence, are in `errata.md` (a copy of `docs/errata.md`).\n\n";
    md += "## Linear models\n\nAbout each spec's `[operating_point]`, at the spec's parameter values; the symbolic matrices and analyses are in the linked files.\n\n| model | linear | state (deviations) | eigenvalues of A | stability | det ctrb | det obsv | RHP zero |\n|---|---|---|---|---|---|---|---|\n";
    md += linear_rows;
    md += "\n";
    md
}

/// `reproduce`'s simulations section: every scenario run and its outputs written.
fn reproduce_simulations(
    specs: &Path,
    out: &Path,
    dir: &mut crate::output::OutDir,
    io: &mut Io,
) -> Result<String, String> {
    // Simulations: every scenario in model-specs/scenarios/.
    let scen_dir = specs.join("scenarios");
    let scenarios = if scen_dir.is_dir() {
        crate::toml_files(&scen_dir)?
    } else {
        vec![]
    };
    let mut md = String::from("## Simulations\n\nEvery scenario in `model-specs/scenarios/`, run on the generated nonlinear model, or on a derived linear model where the scenario says so (`rollgen simulate`). Time histories are in `sim/NAME.csv`.\n\n");
    for (k, f) in scenarios.iter().enumerate() {
        putln!(
            io.err,
            "[{}/{}] simulating {}",
            k + 1,
            scenarios.len(),
            f.display()
        );
        let (sc, run) = crate::simulate::run(f, &mut |_| {})?;
        let files = crate::simulate::write_outputs(&sc, &run, dir, "sim/")?;
        let scene = match crate::simulate::section::write_scene(f, &sc, &run, dir, "sim/") {
            Ok(p) => Some(p),
            Err(e) => {
                putln!(io.err, "note: no 3-D scene of {}: {e}", f.display());
                None
            }
        };
        md += &crate::simulate::section::markdown(&sc, &run, &files, out, scene.as_deref());
    }
    Ok(md)
}

/// `reproduce`'s parameter studies section: every study run and its outputs written.
fn reproduce_studies(
    specs: &Path,
    out: &Path,
    dir: &mut crate::output::OutDir,
    io: &mut Io,
) -> Result<String, String> {
    // Parameter studies: every study in model-specs/studies/.
    let study_dir = specs.join("studies");
    let studies = if study_dir.is_dir() {
        crate::toml_files(&study_dir)?
    } else {
        vec![]
    };
    let mut md = String::from("## Parameter studies\n\nEvery study in `model-specs/studies/` (`rollgen study`); the thesis's values beside ours where it gives them.\n\n");
    for (k, f) in studies.iter().enumerate() {
        putln!(io.err, "[{}/{}] study {}", k + 1, studies.len(), f.display());
        let r = crate::study::run(f, &|_, _| {})?;
        let files = crate::study::write_outputs(&r, dir, "sim/")?;
        md += &crate::study::markdown(&r);
        md += "\n";
        md += &crate::study::summary::report_markdown(&r);
        // The summary's scatter figures stay in the folder; the report shows its histograms
        // and stability region.
        let shown: Vec<PathBuf> = files
            .into_iter()
            .filter(|p| !p.to_string_lossy().contains(".summary_scatter_"))
            .collect();
        md += &figure_links(&shown, out);
    }
    Ok(md)
}

use crate::simulate::section::figure_links;

/// The items that failed their check, each at its file, line and column.
fn failed_items(outcomes: &[rollgen_derive::check::Outcome]) -> String {
    let mut s = String::new();
    for o in outcomes {
        if let Some(f) = &o.failure {
            s += &format!("{}: error: item `{}` ({}): {f}\n", o.at, o.id, o.quantity);
        }
    }
    s + "some published forms failed their check"
}
