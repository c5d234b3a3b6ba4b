//! The `icemill` binary: parses the command line (`cli`), calls the library and prints
//! its lines. Errors are printed with their chain of causes; the exit code is the error's
//! own blame (`icemill::error::Blame`): 2 for bad input, 1 for a failed run, 3 for the
//! test hook's abort.

mod cli;

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use clap::Parser;

use cli::*;
use icemill::error::Error;

use icemill::console;
use icemill::scene::Scene;
use icemill::study::WindowRule;

/// `println!` that lets the reader go away: a closed pipe (`icemill run ... | head -1`)
/// must not stop the run or panic, and every output that matters is a file.
macro_rules! say {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($t)*);
    }};
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // A cause that the message already quotes (thiserror's `{source}`) is not
            // printed again.
            let mut said = e.to_string();
            eprintln!("error: {said}");
            let mut cause = std::error::Error::source(&e);
            while let Some(c) = cause {
                let text = c.to_string();
                if !said.contains(&text) {
                    eprintln!("  caused by: {text}");
                    said.push_str(&text);
                }
                cause = c.source();
            }
            ExitCode::from(e.blame().exit_code())
        }
    }
}

fn load(args: &SceneArgs) -> Result<Scene, Error> {
    Ok(Scene::load(&args.scene, &args.set)?)
}

/// What `-o` names: a directory icemill makes and writes into, or one file.
#[derive(Clone, Copy, PartialEq)]
enum Place {
    Dir,
    File,
}

/// The `-o` a command was given, if any, and what it names.
fn output_place(c: &Command) -> Option<(&Path, Place)> {
    fn dir(o: &Option<PathBuf>) -> Option<(&Path, Place)> {
        o.as_deref().map(|p| (p, Place::Dir))
    }
    match c {
        Command::Mesh { output, .. }
        | Command::Solve { output, .. }
        | Command::Run { output, .. }
        | Command::Export { output, .. } => dir(output),
        Command::Study { what } => match what {
            StudyCommand::Mesh { common, .. }
            | StudyCommand::Sweep { common, .. }
            | StudyCommand::Scatter { common, .. } => dir(&common.output),
            StudyCommand::Collect { .. } => None,
        },
        Command::View { output, .. } | Command::Schema { output } => {
            output.as_deref().map(|p| (p, Place::File))
        }
        Command::Man { output } => Some((output.as_path(), Place::Dir)),
        Command::Import { output, .. } => Some((output.as_path(), Place::File)),
        _ => None,
    }
}

/// `-o` names a place this process can write, checked before any work and without
/// changing anything: an existing directory (or, for a file, not a directory), or else the
/// nearest directory above it that exists, writable.
fn check_output_place(path: &Path, place: Place) -> Result<(), Error> {
    let refuse = |message: String| Error::OutputPlace {
        path: path.display().to_string(),
        message,
    };
    if let Ok(m) = std::fs::metadata(path) {
        match place {
            Place::Dir if !m.is_dir() => {
                return Err(refuse("is a file, not a directory".into()));
            }
            Place::File if m.is_dir() => {
                return Err(refuse("is a directory, not a file".into()));
            }
            _ => {}
        }
    }
    let mut at = if place == Place::Dir && path.is_dir() {
        path.to_path_buf()
    } else {
        path.parent().map_or(PathBuf::from("."), Path::to_path_buf)
    };
    loop {
        if at.as_os_str().is_empty() {
            at = PathBuf::from(".");
        }
        match std::fs::metadata(&at) {
            Ok(m) if m.is_dir() => break,
            Ok(_) => {
                return Err(refuse(format!(
                    "{} is a file, so nothing can be made under it",
                    at.display()
                )));
            }
            Err(_) => match at.parent() {
                Some(up) => at = up.to_path_buf(),
                None => break,
            },
        }
    }
    let c = std::ffi::CString::new(at.as_os_str().as_encoded_bytes())
        .map_err(|_| refuse("holds a nul byte".into()))?;
    // SAFETY: access(2) on a nul-terminated path that lives across the call.
    if unsafe { libc::access(c.as_ptr(), libc::W_OK | libc::X_OK) } != 0 {
        let e = std::io::Error::last_os_error();
        return Err(refuse(format!("{} cannot be written: {e}", at.display())));
    }
    Ok(())
}

fn run(cli: Cli) -> Result<(), Error> {
    if let Some((path, place)) = output_place(&cli.command) {
        check_output_place(path, place)?;
    }
    match cli.command {
        Command::Export {
            scene,
            format: ExportFormat::Lsdyna,
            output,
            quiet,
        } => {
            let s = load(&scene)?;
            let m = icemill::run::build_meshes(&s)?;
            let dir = output.unwrap_or_else(|| Path::new("out").join(&s.name).join("lsdyna"));
            let e = icemill::export::lsdyna(&s, &m, &dir)?;
            if quiet {
                return Ok(());
            }
            say!(
                "{}: {} nodes, {} hexes, {} cohesive elements, {} propeller shells",
                e.path.display(),
                e.nodes,
                e.solids,
                e.cohesive,
                e.shells
            );
            Ok(())
        }
        Command::View { run, output } => {
            let path = icemill::post::view::write(&run, output.as_deref())?;
            say!("{}", path.display());
            say!("  GUI:      paraview --script={}", path.display());
            say!(
                "  headless: pvpython {} --png {}  (Debian's ParaView needs an X server: Xvfb :99 & DISPLAY=:99)",
                path.display(),
                run.join("png").display()
            );
            Ok(())
        }
        Command::Import { file, output } => {
            let what = icemill::post::lsdyna::import(&file, &output)?;
            say!("{}: {what}", output.display());
            Ok(())
        }
        Command::Schema { output } => {
            let text = icemill::scene::json_schema();
            match output {
                Some(path) => icemill::io::write_atomic(&path, |w| w.write_all(text.as_bytes()))?,
                None => {
                    say!("{}", text.trim_end());
                }
            }
            Ok(())
        }
        Command::Completions { shell } => {
            let mut cmd = <Cli as clap::CommandFactory>::command();
            clap_complete::generate(shell, &mut cmd, "icemill", &mut std::io::stdout());
            Ok(())
        }
        Command::Man { output } => {
            let cmd = <Cli as clap::CommandFactory>::command();
            let files = icemill_man(cmd, &output)?;
            for f in files {
                say!("{}", f.display());
            }
            Ok(())
        }
        Command::Check { scene } => {
            let s = load(&scene)?;
            let m = icemill::run::build_meshes(&s)?;
            print(console::mesh_lines(&s, &m));
            say!("{}: ok", scene.scene.display());
            Ok(())
        }
        Command::Mesh {
            scene,
            output,
            sizes,
            quiet,
        } => {
            let s = load(&scene)?;
            if sizes {
                print(console::size_table(&scene.scene, &scene.set)?);
                return Ok(());
            }
            let t = Instant::now();
            let m = icemill::run::build_meshes(&s)?;
            let built = t.elapsed();
            let dir = output.unwrap_or_else(|| Path::new("out").join(&s.name).join("mesh"));
            icemill::run::write_mesh(&m, &s, &dir)?;
            if !quiet {
                print(console::mesh_lines(&s, &m));
                say!(
                    "meshed in {:.2} s, written in {:.2} s to {}",
                    built.as_secs_f64(),
                    (t.elapsed() - built).as_secs_f64(),
                    dir.display()
                );
            }
            Ok(())
        }
        Command::Solve {
            scene,
            set,
            output,
            resume,
            threads,
            quiet,
            force,
            abort_at_step,
        } => {
            set_threads(threads)?;
            let quiet = quiet || !std::io::IsTerminal::is_terminal(&std::io::stderr());
            let opts = icemill::run::RunOptions {
                quiet,
                abort_at_step,
                stop: Some(icemill::run::stop_on_signals().map_err(Error::Signals)?),
            };
            let (s, dir, resuming) = match resume {
                Some(dir) => (Scene::load(&dir.join("scene.yaml"), &[])?, dir, true),
                None => {
                    let path = scene.expect("clap requires a scene");
                    let s = Scene::load(&path, &set)?;
                    let dir = output.unwrap_or_else(|| Path::new("out").join(&s.name).join("run"));
                    (s, dir, false)
                }
            };
            let _lock = icemill::run::claim(&dir, &s, resuming, force)?;
            let summary = icemill::run::run(&s, &dir, &opts, resuming)?;
            say!("{}", console::solve_line(&summary, &dir));
            Ok(())
        }
        Command::Post { dir, post } => {
            let s = icemill::post::post(&dir, &post.options()?)?;
            print(console::post_lines(&dir, &s));
            Ok(())
        }
        Command::Run {
            scene,
            output,
            threads,
            quiet,
            resume,
            force,
            post,
        } => {
            set_threads(threads)?;
            let post_opts = post.options()?;
            let quiet = quiet || !std::io::IsTerminal::is_terminal(&std::io::stderr());
            let s = load(&scene)?;
            post_opts.check_before(&s)?;
            let dir = output.unwrap_or_else(|| Path::new("out").join(&s.name).join("run"));
            let opts = icemill::run::RunOptions {
                quiet,
                abort_at_step: None,
                stop: Some(icemill::run::stop_on_signals().map_err(Error::Signals)?),
            };
            // The checkpoint's fingerprint holds the scene: `run` refuses another's.
            let resuming = resume && dir.join("checkpoint.bin").is_file();
            let _lock = icemill::run::claim(&dir, &s, resuming, force)?;
            if !resuming {
                let set = icemill::run::build_meshes(&s)?;
                icemill::run::write_mesh(&set, &s, &dir.join("mesh"))?;
            }
            let summary = icemill::run::run(&s, &dir, &opts, resuming)?;
            say!("{}", console::solve_line(&summary, &dir));
            let p =
                icemill::post::post(&dir, &post_opts).map_err(|source| Error::PostAfterRun {
                    dir: dir.clone(),
                    source,
                })?;
            print(console::post_lines(&dir, &p));
            Ok(())
        }
        Command::Study { what } => study(what),
        Command::Bench { what } => bench(what),
    }
}

/// `icemill bench mesh` and `icemill bench solve`.
fn bench(what: BenchCommand) -> Result<(), Error> {
    match what {
        BenchCommand::Mesh { size, repeat } => {
            icemill::bench::mesh(&size, repeat, &mut |l| say!("{l}"))?;
            Ok(())
        }
        BenchCommand::Solve {
            size,
            steps,
            threads,
            baseline,
            element,
            fracture,
            repeat,
            from,
        } => {
            let mut cases = Vec::new();
            for e in element {
                let name = match e {
                    BenchElement::Full => "full",
                    BenchElement::Reduced => "reduced",
                };
                cases.extend(fracture.iter().map(|&f| (name, f)));
            }
            let b = icemill::bench::BenchSolve {
                size: &size,
                steps,
                repeat,
                threads: &threads,
                cases,
                from: from.as_deref(),
            };
            icemill::bench::solve(&b, baseline, &mut |l| say!("{l}"))?;
            Ok(())
        }
    }
}

fn study(what: StudyCommand) -> Result<(), Error> {
    use icemill::study::{StudyKind, StudyRequest};
    let mut result = |l: &str| say!("{l}");
    let mut progress = |l: &str| eprintln!("{l}");
    let mut lines = icemill::io::Lines {
        result: &mut result,
        progress: &mut progress,
    };
    let (kind, scene, common, jobs) = match what {
        StudyCommand::Collect { dir } => return icemill::study::collect(&dir, &mut lines),
        StudyCommand::Mesh {
            scene,
            sizes,
            common,
        } => (StudyKind::Mesh { sizes }, scene, common, None),
        StudyCommand::Sweep {
            scene,
            jobs,
            common,
        } => (StudyKind::Sweep, scene, common, jobs),
        StudyCommand::Scatter {
            scene,
            copies,
            shift_nm,
            jobs,
            common,
        } => (StudyKind::Scatter { copies, shift_nm }, scene, common, jobs),
    };
    // Each case is this executable run again (`icemill run`); Slurm tasks too.
    let exe = std::env::current_exe().unwrap_or_else(|_| PathBuf::from("icemill"));
    let window_revolutions = match common.window_revolutions.as_deref() {
        None => None,
        Some(&[a, b]) => Some([a, b]),
        Some(v) => {
            return Err(Error::Post(icemill::post::PostError::Option(format!(
                "--window-revolutions: give two numbers, START,END (got {} values)",
                v.len()
            ))));
        }
    };
    let req = StudyRequest {
        kind,
        window: match (
            window_revolutions,
            common.window_advance,
            common.window_steady,
        ) {
            (Some(r), _, _) => Some(WindowRule::Revolutions(r)),
            (None, Some(mm), _) => Some(WindowRule::Advance(mm, common.passes.unwrap_or(1))),
            (None, None, Some(pass)) => Some(WindowRule::Steady(pass, common.passes.unwrap_or(1))),
            (None, None, None) => None,
        },
        scene,
        set: common.set,
        output: common.output,
        dof: common.dof,
        key_blade: common.key_blade,
        cutoff_hz: common.cutoff,
        order: common.order,
        emit_slurm: common.emit.map(|_| common.cpus_per_task),
        jobs,
        quiet: common.quiet,
        exe,
        stop: Some(icemill::run::stop_on_signals().map_err(Error::Signals)?),
    };
    icemill::study::study(req, &mut lines)
}

/// Render the manual page of `cmd` and of each of its subcommands (`icemill-run.1`, ...)
/// into `dir`, atomically; returns the files written.
/// A page per command and per subcommand, at every level (`icemill-study-mesh.1`): named
/// as the pages refer to each other, with the synopsis as it is typed (`icemill study mesh`).
fn icemill_man(cmd: clap::Command, dir: &Path) -> Result<Vec<std::path::PathBuf>, Error> {
    fn pages(cmd: &clap::Command, name: String, out: &mut Vec<clap::Command>) {
        for sub in cmd.get_subcommands().filter(|c| !c.is_hide_set()) {
            pages(sub, format!("{name}-{}", sub.get_name()), out);
        }
        out.push(cmd.clone().display_name(name));
    }
    icemill::io::create_dir(dir)?;
    let mut cmd = cmd.bin_name("icemill").disable_help_subcommand(true);
    cmd.build();
    let mut all = Vec::new();
    pages(&cmd, cmd.get_name().to_string(), &mut all);
    all.sort_by(|a, b| a.get_display_name().cmp(&b.get_display_name()));
    let mut written = Vec::new();
    for page in all {
        let man = clap_mangen::Man::new(page);
        let path = dir.join(man.get_filename());
        let mut buf = Vec::new();
        man.render(&mut buf)
            .map_err(|source| icemill::io::OutputError::Io {
                path: path.clone(),
                source,
            })?;
        icemill::io::write_atomic(&path, |w| w.write_all(&buf))?;
        written.push(path);
    }
    Ok(written)
}

fn print(lines: Vec<String>) {
    for l in lines {
        say!("{l}");
    }
}

fn set_threads(threads: Option<usize>) -> Result<(), Error> {
    if let Some(n) = threads {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()?;
    }
    Ok(())
}
