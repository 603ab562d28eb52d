//! `rollgen`: derive, check and simulate the equations of motion of rolling robots.

use clap::{Parser, Subcommand, ValueEnum};
use rollgen_derive::report::{self, Format};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "rollgen",
    version,
    about = "Equations of motion of rolling robots, derived from model specs",
    long_about = "rollgen reads a model spec (model-specs/*.toml: parameters, coordinates, frames, bodies,\n\
rolling constraints, gravity, inputs, friction), derives the constrained equations of motion\n\
M̄(q) q̈₂ + N̄(q, q̇₂) = B̄ u by the constrained Lagrangian method with elimination of the\n\
multipliers through q̇ = C(q) q̇₂, and prints them for review.\n\n\
Examples:\n  rollgen derive model-specs/disk_ground.toml\n  rollgen derive model-specs/disk_ground.toml --format latex\n  rollgen derive model-specs/disk_ground.toml --format json --stats\n  rollgen reproduce --out out"
)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Clone, Copy, ValueEnum)]
enum OutFormat {
    Text,
    Latex,
    Json,
}

#[derive(Subcommand)]
enum Cmd {
    /// Derive the equations of motion of one spec and print every intermediate
    /// (energies, A(q), C(q), M̄, N̄ collected by velocity products, B̄).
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
    /// the dropped ones (checked exactly). Example:
    ///   rollgen linearize model-specs/gyrover_system1.toml
    Linearize {
        /// The model spec file (TOML) with [operating_point] and [linear.NAME] sections.
        spec: PathBuf,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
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
    Analyze {
        spec: PathBuf,
        #[arg(long)]
        json: bool,
        /// Parameter values: NAME=VALUE,... (others: spec defaults).
        #[arg(long, value_name = "NAME=VALUE,...")]
        params: Option<String>,
        /// Stability versus a parameter: eigenvalues of A over LO..HI, and the values where
        /// the stability changes, located to 1e-9.
        #[arg(long, value_name = "PARAM=LO..HI")]
        sweep: Option<String>,
        /// Number of grid points of the sweep.
        #[arg(long, default_value_t = 201)]
        points: usize,
        /// Pole placement (one-input models): desired poles, e.g. -2,-3,-1+2i,-1-2i.
        #[arg(long, value_name = "P1,P2,...", allow_hyphen_values = true)]
        poles: Option<String>,
        /// LQR with Q = I and R = I (or --q-diag / --r-diag); prints K and the Riccati residual.
        #[arg(long)]
        lqr: bool,
        #[arg(long, value_name = "Q1,Q2,...", allow_hyphen_values = true)]
        q_diag: Option<String>,
        #[arg(long, value_name = "R1,...", allow_hyphen_values = true)]
        r_diag: Option<String>,
    },
    /// Evaluate M̄, N̄ and B̄ of a spec numerically at a point, for checking a model against
    /// another tool. Parameters not given take their spec values; state names not given are 0.
    ///
    /// Example:
    ///   rollgen eval model-specs/disk_ground.toml --params m=2 --state beta=1.2,alphad=0.3,gammad=5
    Eval {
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
    /// Run a scenario (scenarios/*.toml) on the generated nonlinear model and write its time
    /// histories (CSV) and figures (SVG and PNG) to DIR.
    ///
    /// A scenario names a spec, parameter overrides, the initial state, controllers (state
    /// feedback designed on the spec's linear models by LQR or pole placement, or given
    /// gains), the duration, stop conditions and plots. Example:
    ///   rollgen simulate scenarios/incline_state_feedback.toml --out out
    Simulate {
        scenario: PathBuf,
        #[arg(long)]
        out: PathBuf,
    },
    /// Run a parameter study: a base scenario over a list of cases, in parallel, extracting
    /// spectral peaks (FFT, Hann window), final values and linear-model frequencies per case;
    /// writes CSV, a markdown table (with published values beside) and spectra plots to DIR.
    ///
    /// Example:
    ///   rollgen study model-specs/studies/radius_ratio.toml --out out
    Study {
        study: PathBuf,
        #[arg(long)]
        out: PathBuf,
    },
    /// Derive every spec in model-specs/ and write a report per model to DIR.
    Reproduce {
        /// Output directory (created if missing).
        #[arg(long)]
        out: PathBuf,
        /// Directory of model specs.
        #[arg(long, default_value = "model-specs")]
        specs: PathBuf,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(msg) => {
            eprint!("{msg}");
            if !msg.ends_with('\n') {
                eprintln!();
            }
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<(), String> {
    match cli.cmd {
        Cmd::Derive { spec, format, stats } => {
            let (mut sys, eqs) = rollgen_derive::derive_file(&spec).map_err(|d| d.render())?;
            let fmt = match format {
                OutFormat::Text => Format::Text,
                OutFormat::Latex => Format::Latex,
                OutFormat::Json => Format::Json,
            };
            print!("{}", report::report(&mut sys, &eqs, fmt));
            if stats {
                print!("{}", report::stats(&sys, &eqs));
            }
            Ok(())
        }
        Cmd::Reproduce { out, specs } => reproduce(&out, &specs),
        Cmd::Study { study, out } => {
            let bar = indicatif::ProgressBar::new(1);
            bar.set_message(study.display().to_string());
            let r = rollgen::study::run(&study, &|k, n| {
                bar.set_length(n as u64);
                bar.set_position(k as u64);
            })?;
            bar.finish_and_clear();
            print!("{}", rollgen::study::markdown(&r));
            for f in rollgen::study::write_outputs(&r, &out)? {
                println!("wrote {}", f.display());
            }
            Ok(())
        }
        Cmd::Simulate { scenario, out } => {
            let bar = indicatif::ProgressBar::new(1000);
            bar.set_style(
                indicatif::ProgressStyle::with_template("{msg} [{bar:40}] {percent}% ({elapsed})")
                    .unwrap()
                    .progress_chars("=> "),
            );
            bar.set_message(scenario.display().to_string());
            let (sc, run) =
                rollgen::simulate::run(&scenario, &mut |f| bar.set_position((f * 1000.0) as u64))?;
            bar.finish_and_clear();
            let files = rollgen::simulate::write_outputs(&sc, &run, &out)?;
            println!(
                "{}: {} to t = {:.3} s in {} steps ({} evaluations)",
                sc.scenario.name,
                run.model.name(),
                run.t_end,
                run.steps,
                run.evaluations
            );
            for g in &run.gains {
                println!("  control: {g}");
            }
            for (n, t) in &run.events {
                println!("  event: {n} at t = {t:.6} s");
            }
            for f in files {
                println!("  wrote {}", f.display());
            }
            Ok(())
        }
        Cmd::Eval {
            spec,
            params,
            state,
            json,
        } => {
            let p = rollgen::parse_assignments(params.as_deref())?;
            let st = rollgen::parse_assignments(state.as_deref())?;
            print!("{}", rollgen::eval_model(&spec, &p, &st, json)?);
            Ok(())
        }
        Cmd::Linearize { spec, json, params } => {
            let (mut sys, eqs) = rollgen_derive::derive_file(&spec).map_err(|d| d.render())?;
            let lin = rollgen_derive::linear::linearize(&mut sys, &eqs).map_err(|d| d.render())?;
            let b = rollgen_derive::control::bindings(&sys, &rollgen::parse_assignments(params.as_deref())?)?;
            if json {
                let v = rollgen_derive::linear_report::linearize_json(&sys, &lin, &b);
                println!("{}", serde_json::to_string_pretty(&v).unwrap());
            } else {
                print!(
                    "{}",
                    rollgen_derive::linear_report::linearize_text(&mut sys, &lin, &b)
                );
            }
            Ok(())
        }
        Cmd::Analyze {
            spec,
            json,
            params,
            sweep,
            points,
            poles,
            lqr,
            q_diag,
            r_diag,
        } => {
            let opts = rollgen::AnalyzeOptions {
                json,
                params: rollgen::parse_assignments(params.as_deref())?,
                sweep: sweep.as_deref().map(rollgen::parse_sweep).transpose()?,
                points,
                poles: poles.as_deref().map(rollgen::parse_complex_list).transpose()?,
                lqr: lqr || q_diag.is_some() || r_diag.is_some(),
                q_diag: q_diag.as_deref().map(rollgen::parse_f64_list).transpose()?,
                r_diag: r_diag.as_deref().map(rollgen::parse_f64_list).transpose()?,
            };
            print!("{}", rollgen::analyze(&spec, &opts)?);
            Ok(())
        }
        Cmd::Check { specs, errata } => {
            let outcomes = rollgen::check_all(&specs)?;
            print!("{}", check_table(&outcomes));
            let line = rollgen_derive::check::summary(&outcomes);
            println!("{line}");
            if let Some(path) = errata {
                let findings = rollgen::scenario_findings(&specs)?;
                std::fs::write(&path, rollgen::errata_markdown(&outcomes, &findings))
                    .map_err(|e| e.to_string())?;
                eprintln!("wrote {}", path.display());
            }
            if outcomes.iter().any(|o| o.failure.is_some()) {
                return Err("some published forms failed their check".into());
            }
            Ok(())
        }
    }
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

fn reproduce(out: &Path, specs: &Path) -> Result<(), String> {
    std::fs::create_dir_all(out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let files = rollgen::toml_files(specs)?;
    let mut md = String::from("# rollgen reproduce\n\nEvery model spec derived, and the published forms checked against the derivation.\n\n");
    md += "## Models\n\n| model | source | coordinates | independent | derive time | ops after CSE |\n|---|---|---|---|---|---|\n";
    let mut sections = String::new();
    let mut linear_rows = String::new();
    for (k, f) in files.iter().enumerate() {
        eprintln!("[{}/{}] deriving {}", k + 1, files.len(), f.display());
        let t0 = std::time::Instant::now();
        let (mut sys, eqs) = rollgen_derive::derive_file(f).map_err(|d| d.render())?;
        let dt = t0.elapsed();
        let text = report::report(&mut sys, &eqs, Format::Text);
        let latex = report::report(&mut sys, &eqs, Format::Latex);
        std::fs::write(out.join(format!("{}.txt", sys.name)), text).map_err(|e| e.to_string())?;
        std::fs::write(out.join(format!("{}.tex.txt", sys.name)), &latex).map_err(|e| e.to_string())?;
        let ops = report::stats_of(&sys, &eqs).cse.total();
        md += &format!(
            "| [{}]({}.txt) | {} | {} | {} | {:.1} ms | {} |\n",
            sys.name,
            sys.name,
            sys.source,
            eqs.coords.len(),
            eqs.independent.len(),
            dt.as_secs_f64() * 1e3,
            ops
        );
        sections += &format!("### {}\n\n{}\n\n```text\n{}```\n\n", sys.name, sys.title, latex);
        let la = rollgen_derive::analyze(&mut sys, &eqs).map_err(|d| d.render())?;
        if !la.linearization.models.is_empty() || !la.steady.is_empty() || !la.relations.is_empty() {
            use rollgen_derive::linear_report as lr;
            let b = rollgen_derive::control::bindings(&sys, &[])?;
            let mut text = lr::linearize_text(&mut sys, &la.linearization, &b);
            text += "\n";
            text += &lr::analyze_text(&mut sys, &la, &b);
            std::fs::write(out.join(format!("{}.linear.txt", sys.name)), text).map_err(|e| e.to_string())?;
            for (m, an) in la.linearization.models.iter().zip(&la.analyses) {
                let na = lr::numeric_analysis(&sys, an, &b)?;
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
        }
    }
    eprintln!("checking published forms");
    let outcomes = rollgen::check_all(specs)?;
    md += &format!(
        "\n## Published versus derived\n\n`{}`\n\n```text\n{}```\n\n",
        rollgen_derive::check::summary(&outcomes),
        check_table(&outcomes)
    );
    md += "The errata, with their evidence, are in `errata.md` (a copy of `docs/errata.md`).\n\n";
    md += "## Linear models\n\nAbout each spec's `[operating_point]`, at the spec's parameter values; the symbolic matrices and analyses are in the linked files.\n\n| model | linear | state (deviations) | eigenvalues of A | stability | det ctrb | det obsv | RHP zero |\n|---|---|---|---|---|---|---|---|\n";
    md += &linear_rows;
    md += "\n";
    let findings = rollgen::scenario_findings(specs)?;
    std::fs::write(
        out.join("errata.md"),
        rollgen::errata_markdown(&outcomes, &findings),
    )
    .map_err(|e| e.to_string())?;
    // Simulations: every scenario in model-specs/scenarios/.
    let scen_dir = specs.join("scenarios");
    let scenarios = if scen_dir.is_dir() {
        rollgen::toml_files(&scen_dir)?
    } else {
        vec![]
    };
    md += "## Simulations\n\nEvery scenario in `model-specs/scenarios/`, run on the generated nonlinear model, or on a derived linear model where the scenario says so (`rollgen simulate`). Time histories are in `sim/NAME.csv`.\n\n";
    let sim_out = out.join("sim");
    for (k, f) in scenarios.iter().enumerate() {
        eprintln!("[{}/{}] simulating {}", k + 1, scenarios.len(), f.display());
        let (sc, run) = rollgen::simulate::run(f, &mut |_| {})?;
        let files = rollgen::simulate::write_outputs(&sc, &run, &sim_out)?;
        md += &format!(
            "### {}\n\n{} ({}). Model `{}`{}, integrated to t = {:.3} s in {} steps.\n\n",
            sc.scenario.name,
            sc.scenario.title,
            sc.scenario.source,
            run.model.name(),
            match &sc.scenario.linear {
                Some(l) => format!(" (its linear model `[linear.{l}]`)"),
                None => String::new(),
            },
            run.t_end,
            run.steps
        );
        for g in &run.gains {
            md += &format!("- control: `{g}`\n");
        }
        for (n, t) in &run.events {
            md += &format!("- event: {n} at t = {t:.6} s\n");
        }
        md += "\n";
        for p in files.iter().filter(|p| p.extension().is_some_and(|e| e == "png")) {
            let rel = p.strip_prefix(out).unwrap_or(p);
            md += &format!("![{}]({})\n\n", rel.display(), rel.display());
        }
    }
    // Parameter studies: every study in model-specs/studies/.
    let study_dir = specs.join("studies");
    let studies = if study_dir.is_dir() {
        rollgen::toml_files(&study_dir)?
    } else {
        vec![]
    };
    md += "## Parameter studies\n\nEvery study in `model-specs/studies/` (`rollgen study`); the thesis's values beside ours where it gives them.\n\n";
    for (k, f) in studies.iter().enumerate() {
        eprintln!("[{}/{}] study {}", k + 1, studies.len(), f.display());
        let r = rollgen::study::run(f, &|_, _| {})?;
        let files = rollgen::study::write_outputs(&r, &sim_out)?;
        md += &rollgen::study::markdown(&r);
        md += "\n";
        for p in files.iter().filter(|p| p.extension().is_some_and(|e| e == "png")) {
            let rel = p.strip_prefix(out).unwrap_or(p);
            md += &format!("![{}]({})\n\n", rel.display(), rel.display());
        }
    }
    md += "## Derived equations (LaTeX)\n\n";
    md += &sections;
    std::fs::write(out.join("report.md"), &md).map_err(|e| e.to_string())?;
    eprintln!("wrote {}", out.join("report.md").display());
    if outcomes.iter().any(|o| o.failure.is_some()) {
        return Err("some published forms failed their check".into());
    }
    Ok(())
}
