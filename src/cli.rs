//! The command line's types: what `icemill` accepts, with clap's derive. Every option's
//! help text is here; `main.rs` dispatches.

use std::path::PathBuf;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "icemill",
    version,
    about = "Simulate a ship propeller milling an ice block and predict the ice loads on its blades",
    long_about = "Simulate a ship propeller milling an ice block and predict the ice loads on its blades.\n\nA run is described by one YAML scene (see assets/scenes/baseline.yaml and the README's scene reference). Any field can be overridden with --set PATH=VALUE, validated like the file."
)]
pub(crate) struct Cli {
    #[command(subcommand)]
    pub(crate) command: Command,
}

#[derive(clap::Args, Clone)]
pub(crate) struct SceneArgs {
    /// The scene file (YAML).
    pub(crate) scene: PathBuf,
    /// Override a scene field, e.g. `--set mesh.size=S4` or `--set post.window_s=[0.1,0.2]`
    /// (repeatable; VALUE is YAML).
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub(crate) set: Vec<String>,
}

#[derive(Subcommand)]
pub(crate) enum Command {
    /// Validate a scene without running anything; print what it resolves to.
    Check {
        #[command(flatten)]
        scene: SceneArgs,
    },
    /// Build the propeller surface and the ice mesh; write STL, VTK and mesh.json.
    Mesh {
        #[command(flatten)]
        scene: SceneArgs,
        /// Output directory (default: out/<scene name>/mesh).
        #[arg(short, long, value_name = "DIR")]
        output: Option<PathBuf>,
        /// Print the cost estimate for S1..S4 side by side instead of writing a mesh.
        #[arg(long)]
        sizes: bool,
        /// Print nothing but errors.
        #[arg(short, long)]
        quiet: bool,
    },
    /// Run the explicit dynamics of a scene into a run directory (energy.csv, run.log,
    /// checkpoints, run.json).
    Solve {
        /// The scene file (YAML); not needed with --resume.
        #[arg(required_unless_present = "resume")]
        scene: Option<PathBuf>,
        /// Override a scene field (repeatable), as for `mesh`.
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<String>,
        /// Run directory (default: out/<scene name>/run).
        #[arg(short, long, value_name = "DIR")]
        output: Option<PathBuf>,
        /// Continue the run in DIR from its last checkpoint (bitwise as if never stopped).
        #[arg(long, value_name = "DIR", conflicts_with_all = ["scene", "output", "set"])]
        resume: Option<PathBuf>,
        /// Worker threads (default: all cores). Results do not depend on it.
        #[arg(long)]
        threads: Option<usize>,
        /// No progress bar and no log lines on the terminal.
        #[arg(short, long)]
        quiet: bool,
        /// Replace the run of another scene that the run directory holds (refused without).
        #[arg(long, conflicts_with = "resume")]
        force: bool,
        /// Test hook: exit abruptly at this step, as if killed.
        #[arg(long, hide = true)]
        abort_at_step: Option<u64>,
    },
    /// Post-process a run directory: statistics, filtered loads, peaks, plots, report.md.
    Post {
        /// The run directory (as written by `solve` or `run`).
        dir: PathBuf,
        #[command(flatten)]
        post: PostArgs,
    },
    /// Mesh, solve and post-process a scene into one run directory.
    Run {
        #[command(flatten)]
        scene: SceneArgs,
        /// Run directory (default: out/<scene name>/run).
        #[arg(short, long, value_name = "DIR")]
        output: Option<PathBuf>,
        /// Worker threads (default: all cores). Results do not depend on it.
        #[arg(long)]
        threads: Option<usize>,
        /// No progress bar and no log lines on the terminal.
        #[arg(short, long)]
        quiet: bool,
        /// If the run directory holds a checkpoint of this same scene (a run that was
        /// killed or requeued), continue from it, bitwise as if never stopped; else start
        /// fresh. A checkpoint of another scene is an error.
        #[arg(long)]
        resume: bool,
        /// Replace the run of another scene that the run directory holds (refused without).
        #[arg(long, conflicts_with = "resume")]
        force: bool,
        #[command(flatten)]
        post: PostArgs,
    },
    /// Many runs of a scene: a mesh study (accuracy against cost), a parametric sweep, the
    /// scatter of chance; and the aggregation of a study's finished cases.
    Study {
        #[command(subcommand)]
        what: StudyCommand,
    },
    /// Measure speed and memory (figures for the notes, not tests).
    Bench {
        #[command(subcommand)]
        what: BenchCommand,
    },
    /// Write the scene as another solver's input: an LS-DYNA keyword deck (icemill.k) of
    /// the same mesh, materials, motion, contacts and outputs, to run the case there too.
    Export {
        #[command(flatten)]
        scene: SceneArgs,
        /// The solver whose input to write.
        #[arg(long, value_enum, default_value_t = ExportFormat::Lsdyna)]
        format: ExportFormat,
        /// Output directory (default: out/<scene name>/lsdyna).
        #[arg(short, long, value_name = "DIR")]
        output: Option<PathBuf>,
        /// Print nothing but errors.
        #[arg(short, long)]
        quiet: bool,
    },
    /// Write a ParaView script (RUN/view.py) that opens the run's frames: the ice by von
    /// Mises stress, the cracks by damage, the propeller; `pvpython RUN/view.py --png DIR`
    /// renders every frame without a window.
    View {
        /// The run directory.
        run: PathBuf,
        /// Where to write the script (default: RUN/view.py).
        #[arg(short, long, value_name = "FILE")]
        output: Option<PathBuf>,
    },
    /// Read LS-DYNA's ASCII rcforc or glstat (from running `icemill export`'s deck) into a
    /// CSV that pandas and `icemill post --measured` read: rcforc's main sides by blade
    /// (`blade0_Fx_N` ..., the hub's `hub_`, moments about the origin `origin_Mx_Nm`), or
    /// glstat's columns (`kinetic_energy_J`, ...); time first, `time_s`.
    Import {
        /// The rcforc or glstat file (told apart by its content).
        file: PathBuf,
        /// The CSV to write.
        #[arg(short, long, value_name = "FILE.csv")]
        output: PathBuf,
    },
    /// Print the JSON Schema of the scene file, for editors that complete and check YAML
    /// (the same as assets/scene.schema.json).
    Schema {
        /// Write it to FILE instead of stdout.
        #[arg(short, long, value_name = "FILE")]
        output: Option<PathBuf>,
    },
    /// Print a shell's completion script for icemill (bash, zsh, fish, elvish, powershell).
    Completions {
        /// The shell.
        shell: clap_complete::Shell,
    },
    /// Write icemill's manual pages (icemill.1 and one per command) into a directory.
    Man {
        /// Output directory.
        #[arg(short, long, value_name = "DIR", default_value = ".")]
        output: PathBuf,
    },
}

#[derive(Clone, Copy, clap::ValueEnum)]
pub(crate) enum ExportFormat {
    /// LS-DYNA keyword format (also read by OpenRadioss's starter).
    Lsdyna,
}

#[derive(Subcommand)]
pub(crate) enum StudyCommand {
    /// The scene at each mesh size, one after the other with every core: loads and cost
    /// against the size, differences from the finest.
    Mesh {
        /// The scene file (YAML).
        scene: PathBuf,
        /// Mesh sizes (S1..S4, d/N or mm), coarsest first is fastest to see.
        #[arg(long, value_delimiter = ',', default_value = "S4,S3,S2,S1")]
        sizes: Vec<String>,
        #[command(flatten)]
        common: StudyArgs,
    },
    /// Every combination of the values given, e.g. `--set motion.rotation_rps=3,4,5,6,7`.
    Sweep {
        /// The scene file (YAML).
        scene: PathBuf,
        /// Cases at a time (default: the number of cores; each case then gets one thread).
        #[arg(long)]
        jobs: Option<usize>,
        #[command(flatten)]
        common: StudyArgs,
    },
    /// Copies of the scene with the ice block moved by 0, 1, 2, ... nm: how much of each
    /// load statistic is chance (the spread of the copies), the yardstick for other studies.
    Scatter {
        /// The scene file (YAML).
        scene: PathBuf,
        /// How many copies (2 to 100).
        #[arg(long, default_value_t = 6)]
        copies: usize,
        /// The shift between consecutive copies, nm (0.001 to 1000).
        #[arg(long, default_value_t = 1.0)]
        shift_nm: f64,
        /// Cases at a time (default: the number of cores; each case then gets one thread).
        #[arg(long)]
        jobs: Option<usize>,
        #[command(flatten)]
        common: StudyArgs,
    },
    /// Aggregate the finished cases of a study directory (wherever they ran).
    Collect {
        /// The study directory.
        dir: PathBuf,
    },
}

#[derive(clap::Args, Clone)]
#[command(group(clap::ArgGroup::new("pass_rule").args(["window_advance", "window_steady"])))]
pub(crate) struct StudyArgs {
    /// A field for every case (`PATH=VALUE`), or swept over a comma list
    /// (`PATH=V1,V2,...`; several make a grid). Repeatable.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub(crate) set: Vec<String>,
    /// Study directory (default: out/<scene name>/study-<kind>).
    #[arg(short, long, value_name = "DIR")]
    pub(crate) output: Option<PathBuf>,
    /// Key-blade DOF to aggregate (as in loads.csv after `bladeK_`: Fx_N .. Mz_Nm, F_N, M_Nm
    /// about the centre; spindle_Mx_Nm .. spindle_M_Nm, spindle_torque_Nm about the spindle
    /// point, with the generator's propeller).
    #[arg(long, value_delimiter = ',')]
    pub(crate) dof: Option<Vec<String>>,
    /// The blade whose loads are aggregated (default: in each case, the blade that carries
    /// the most load over its window, the one passing through the ice).
    #[arg(long)]
    pub(crate) key_blade: Option<u32>,
    /// Low-pass cutoff (Hz) and order passed to each case's post.
    #[arg(long, default_value_t = 200.0)]
    pub(crate) cutoff: f64,
    #[arg(long, default_value_t = 4)]
    pub(crate) order: usize,
    /// The analysis window in revolutions of the propeller, `START,END`: each case runs to
    /// END/n and is analysed over START/n to END/n, n its rotation rate, so that cases at
    /// other rotations are compared over the same blade angles (the same passes). SPEC's
    /// 0.15 to 0.2 s at 5 rps is `0.75,1`.
    #[arg(long, value_delimiter = ',', value_name = "START,END")]
    pub(crate) window_revolutions: Option<Vec<f64>>,
    /// The analysis window as one blade pass where the propeller has advanced MM: each case
    /// runs to and is analysed over the blade pass (1/(Z n) s, at the blades' phase of t = 0)
    /// centred nearest MM / V, so that cases at other rotations and advances are seen over
    /// one pass, at the same blade angles and the same place in the ice (within half a
    /// chip). SPEC's 0.15 to 0.2 s of the baseline is `87.5`. For a block, whose loads
    /// change with the propeller's place in it; on a long sheet in steady milling,
    /// --window-revolutions.
    #[arg(long, value_name = "MM", conflicts_with = "window_revolutions")]
    pub(crate) window_advance: Option<f64>,
    /// The analysis window as a blade pass of steady milling: each case runs to and is
    /// analysed over the PASS-th blade pass (1/(Z n) s, at the blades' phase of t = 0;
    /// default the first) that starts once the disc is into the ice by the blades' depth
    /// in the cut radii (with the clearance), so that no case, at any advance or depth, is
    /// seen over its entry. With 2 the pass before the window is a steady one too, so the
    /// steady-milling check compares two steady passes. For a sweep of the advance or the
    /// depth on a long sheet.
    #[arg(long, value_name = "PASS", num_args = 0..=1, default_missing_value = "1",
          conflicts_with_all = ["window_revolutions", "window_advance"])]
    pub(crate) window_steady: Option<u32>,
    /// With --window-advance or --window-steady: the window is N blade passes from the
    /// rule's pass (default 1), and each case runs to its end. `icemill post` sees a window
    /// of two or more passes pass by pass, each on the blade in the ice, and the study
    /// compares the cases pass for pass, with standard errors.
    #[arg(long, value_name = "N", requires = "pass_rule")]
    pub(crate) passes: Option<u32>,
    /// Write the cases and a job script for this scheduler instead of running them.
    #[arg(long, value_parser = ["slurm"])]
    pub(crate) emit: Option<String>,
    /// Threads per case in the emitted job script.
    #[arg(long, default_value_t = 2)]
    pub(crate) cpus_per_task: usize,
    /// No progress lines.
    #[arg(short, long)]
    pub(crate) quiet: bool,
}

#[derive(clap::Args, Clone)]
pub(crate) struct PostArgs {
    /// Analysis window in s, as `START,END` (default: the scene's post.window_s).
    #[arg(long, value_delimiter = ',', value_name = "START,END")]
    pub(crate) window: Option<Vec<f64>>,
    /// Cutoff of the zero-phase Butterworth low-pass (Hz).
    #[arg(long, default_value_t = 200.0)]
    pub(crate) cutoff: f64,
    /// Order of the low-pass (1 to 8).
    #[arg(long, default_value_t = 4)]
    pub(crate) order: usize,
    /// The blade whose loads are reported first, the one with the load cell (default: the
    /// blade that carries the most load over the window, the one passing through the ice).
    #[arg(long)]
    pub(crate) key_blade: Option<u32>,
    /// A measured series to compare with: CSV, first column `time_s` (or `time_ms`), then
    /// loads named as in loads.csv or as the key blade's DOF (`F_kN`, `My_Nm`, ...).
    #[arg(long, value_name = "FILE.csv")]
    pub(crate) measured: Option<PathBuf>,
    /// With --measured: filter both series alike before their peaks are found (`filtered`:
    /// the --cutoff and --order low-pass on each), or neither (`raw`).
    #[arg(long, value_enum, default_value_t = icemill::post::compare::Compare::Filtered)]
    pub(crate) compare: icemill::post::compare::Compare,
    /// With --measured: the point the key blade's measured moments (`M_Nm`, `My_Nm`, ...)
    /// are about: `spindle`, the blade's spindle point where a hub-mounted blade
    /// dynamometer measures, or `centre`, the propeller centre (default: spindle where the
    /// run wrote it, else centre).
    #[arg(long, value_enum)]
    pub(crate) moment_point: Option<icemill::post::MomentPoint>,
    /// Add the water's load (the `hydrodynamic_load` effect's B-series open-water share) to
    /// the loads of a run solved without it, before anything is computed from them: what
    /// the run would have written with it named, since the water's load moves no ice.
    #[arg(long)]
    pub(crate) hydrodynamic: bool,
}

impl PostArgs {
    pub(crate) fn options(&self) -> Result<icemill::post::PostOptions, icemill::post::PostError> {
        let window = match self.window.as_deref() {
            None => None,
            Some(&[a, b]) => Some([a, b]),
            Some(w) => {
                return Err(icemill::post::PostError::Option(format!(
                    "--window: give two times in s, START,END (got {} values)",
                    w.len()
                )));
            }
        };
        Ok(icemill::post::PostOptions {
            window,
            cutoff_hz: self.cutoff,
            order: self.order,
            key_blade: self.key_blade,
            measured: self.measured.clone(),
            compare: self.compare,
            moment_point: self.moment_point,
            hydrodynamic: self.hydrodynamic,
        })
    }
}

#[derive(Subcommand)]
pub(crate) enum BenchCommand {
    /// Time meshing the baseline block (with cohesive insertion) and report peak memory.
    Mesh {
        /// Mesh size: S1..S4, d/N or mm.
        #[arg(long, default_value = "S1")]
        size: String,
        /// Repetitions; the median is reported.
        #[arg(long, default_value_t = 5)]
        repeat: usize,
    },
    /// Grind time of the solver on the baseline block: ns per hex per step, by stage,
    /// with and without fracture.
    Solve {
        /// Mesh size: S1..S4, d/N or mm.
        #[arg(long, default_value = "S2")]
        size: String,
        /// Steps to time (after 20 warm-up steps).
        #[arg(long, default_value_t = 200)]
        steps: u64,
        /// Thread counts to compare.
        #[arg(long, value_delimiter = ',', default_value = "1,2")]
        threads: Vec<usize>,
        /// Also time the baseline (non-AVX2) kernels, for the ratio.
        #[arg(long)]
        baseline: bool,
        /// Elements to time.
        #[arg(long, value_delimiter = ',', default_value = "full,reduced")]
        element: Vec<BenchElement>,
        /// With fracture (cohesive elements), without, or both.
        #[arg(long, value_delimiter = ',', default_value = "true,false")]
        fracture: Vec<bool>,
        /// Timed windows of `steps` each; the fastest is reported per stage (this
        /// machine's timings vary by a third from run to run).
        #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..))]
        repeat: u64,
        /// Time the step from the last checkpoint of the run in DIR, with its scene: a
        /// real milling state (e.g. `icemill solve assets/scenes/baseline.yaml --set
        /// mesh.size=S4 --set time.end_s=0.012 -o DIR`), instead of the loaded block;
        /// --size, --element and --fracture are the run's then.
        #[arg(long, value_name = "DIR")]
        from: Option<PathBuf>,
    },
}

#[derive(Clone, Copy, clap::ValueEnum)]
pub(crate) enum BenchElement {
    Full,
    Reduced,
}
