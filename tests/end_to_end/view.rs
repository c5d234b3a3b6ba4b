//! `icemill view RUN`: the ParaView script of a short run renders every frame headless
//! (with pvpython under an Xvfb server; CI installs both, see .ci/run, and they are
//! required there), and it refuses a directory without frames by name.

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::common::{icemill, text};

fn have(cmd: &str) -> bool {
    Command::new("sh")
        .args(["-c", &format!("command -v {cmd}")])
        .stdout(Stdio::null())
        .status()
        .map(|s| s.success())
        .unwrap_or(false)
}

/// An X server of its own for the test, stopped when dropped. Its display is the first
/// from one of this process's own without a lock file (an X server killed outright leaves
/// its lock behind, and a new one would not start there); `-noreset` keeps it from
/// resetting as its last client leaves, when the next client would find no server.
struct Xvfb(std::process::Child, String);

impl Xvfb {
    fn start() -> Xvfb {
        let first = 90 + std::process::id() % 800;
        let n = (first..first + 100)
            .find(|n| !std::path::Path::new(&format!("/tmp/.X{n}-lock")).exists())
            .expect("a free X display");
        let display = format!(":{n}");
        let child = Command::new("Xvfb")
            .args([
                display.as_str(),
                "-screen",
                "0",
                "1024x768x24",
                "-nolisten",
                "tcp",
                "-noreset",
            ])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("Xvfb starts");
        // Ready once a client can connect to its socket.
        let socket = format!("/tmp/.X11-unix/X{n}");
        let t = Instant::now();
        while std::os::unix::net::UnixStream::connect(&socket).is_err()
            && t.elapsed() < Duration::from_secs(30)
        {
            std::thread::sleep(Duration::from_millis(100));
        }
        Xvfb(child, display)
    }
}

impl Drop for Xvfb {
    fn drop(&mut self) {
        // SIGTERM: the server removes its lock file and socket as it goes.
        // SAFETY: kill(2) on the pid of a child this value owns and has not yet waited for.
        unsafe { libc::kill(self.0.id() as i32, libc::SIGTERM) };
        let t = Instant::now();
        while matches!(self.0.try_wait(), Ok(None)) && t.elapsed() < Duration::from_secs(5) {
            std::thread::sleep(Duration::from_millis(20));
        }
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

#[test]
fn the_view_script_renders_every_frame_of_a_run() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    let o = icemill(&[
        "solve",
        "assets/scenes/quick.yaml",
        "--set",
        "mesh.size=20",
        "--set",
        "time.end_s=3e-3",
        "--set",
        "time.field_interval_s=1e-3",
        "-q",
        "-o",
        run.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let o = icemill(&["view", run.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let script = run.join("view.py");
    let body = std::fs::read_to_string(&script).unwrap();
    assert!(body.contains("von_mises") && body.contains("\"active\""));
    // The frames the run wrote: 0, 1, 2 and 3 ms.
    let frames = std::fs::read_to_string(run.join("ice.pvd"))
        .unwrap()
        .matches("<DataSet")
        .count();
    assert_eq!(frames, 4);

    let available = have("pvpython") && have("Xvfb");
    if std::env::var_os("CI").is_some() {
        assert!(available, "CI must have pvpython and Xvfb (see .ci/run)");
    }
    if !available {
        eprintln!("pvpython or Xvfb missing: the script was not rendered");
        return;
    }
    let x = Xvfb::start();
    // The script moves with its run: render it from a copy of the run directory.
    let moved = dir.path().join("moved");
    std::fs::rename(&run, &moved).unwrap();
    let png = dir.path().join("png");
    // On a loaded machine pvpython's XOpenDisplay against a live Xvfb fails now and then
    // (measured here: 1 in 4 with two runs on the two cores, while xdpyinfo connects 30 in
    // 30): that is the harness's X server, not the script, so it is tried again.
    let render = || {
        Command::new("pvpython")
            .arg(moved.join("view.py"))
            .args(["--png", png.to_str().unwrap(), "--size", "480x270"])
            .env("DISPLAY", &x.1)
            .output()
            .unwrap()
    };
    let mut o = render();
    for _ in 0..4 {
        if o.status.success() || !text(&o.stderr).contains("bad X server connection") {
            break;
        }
        std::thread::sleep(Duration::from_millis(500));
        o = render();
    }
    assert!(o.status.success(), "pvpython: {}", text(&o.stderr));
    // The crack legend shows only on frames with an active crack: none in 3 ms.
    let activated = {
        let e = std::fs::read_to_string(moved.join("energy.csv")).unwrap();
        let mut lines = e.lines();
        let k = lines
            .next()
            .unwrap()
            .split(',')
            .position(|c| c == "activated_cohesive")
            .unwrap();
        lines
            .map(|l| l.split(',').nth(k).unwrap().parse::<f64>().unwrap())
            .fold(0.0, f64::max)
    };
    assert_eq!(activated, 0.0);
    let out = text(&o.stdout);
    assert!(out.contains("the crack legend on 0"), "{out}");
    let mut images: Vec<_> = std::fs::read_dir(&png)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    images.sort();
    assert_eq!(images.len(), frames, "{images:?}");
    for p in &images {
        // A blank 480x270 picture compresses to about 1 kB; the ice, the propeller and
        // the colour bars take several times that.
        let bytes = std::fs::metadata(p).unwrap().len();
        assert!(bytes > 8_000, "{}: {bytes} bytes", p.display());
    }
    // Any cell field, the last frame only.
    let last = dir.path().join("last");
    let o = Command::new("pvpython")
        .arg(moved.join("view.py"))
        .args([
            "--png",
            last.to_str().unwrap(),
            "--size",
            "480x270",
            "--field",
            "plastic_strain",
            "--last",
        ])
        .env("DISPLAY", &x.1)
        .output()
        .unwrap();
    assert!(o.status.success(), "pvpython: {}", text(&o.stderr));
    assert!(
        text(&o.stdout).contains("1 frames of plastic_strain"),
        "{}",
        text(&o.stdout)
    );
    let names: Vec<String> = std::fs::read_dir(&last)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, [format!("frame_{:05}.png", frames - 1)]);
}

#[test]
fn view_refuses_a_directory_without_frames() {
    let dir = tempfile::tempdir().unwrap();
    let o = icemill(&["view", dir.path().to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    assert!(
        text(&o.stderr).contains("scene.yaml"),
        "{}",
        text(&o.stderr)
    );
}

/// Every string the script holds is a Python literal: a scene name and a run directory
/// full of quotes and braces (a run directory with a backslash too) parse as the script's NAME and RUN,
/// exactly, and inject nothing (python3 parses the script and evaluates only literals).
#[test]
fn the_view_script_quotes_every_name_it_holds() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("we\"ird'{run}\\dir");
    std::fs::create_dir_all(&run).unwrap();
    let name = "q\"uote'); import os; os.system(\"echo pwned\") #{x} next";
    let yaml = std::fs::read_to_string("assets/scenes/quick.yaml")
        .unwrap()
        .replace(
            "name: quick",
            &format!("name: {}", serde_json::to_string(name).unwrap()),
        );
    std::fs::write(run.join("scene.yaml"), yaml).unwrap();
    write_collection(&run);
    let script = tmp.path().join("view.py");
    let o = icemill(&[
        "view",
        run.to_str().unwrap(),
        "-o",
        script.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let check = r#"
import ast, json, sys
tree = ast.parse(open(sys.argv[1], encoding="utf-8").read())
found = {}
for node in tree.body:
    if isinstance(node, ast.Assign) and isinstance(node.targets[0], ast.Name):
        if node.targets[0].id in ("NAME", "RUN"):
            found[node.targets[0].id] = ast.literal_eval(node.value)
print(json.dumps(found))
"#;
    let out = Command::new("python3")
        .args(["-c", check, script.to_str().unwrap()])
        .output()
        .expect("python3 (CI has it)");
    assert!(out.status.success(), "{}", text(&out.stderr));
    let found: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(found["NAME"], name);
    assert_eq!(
        found["RUN"],
        std::fs::canonicalize(&run).unwrap().to_str().unwrap()
    );
}

/// A collection `ice.pvd` as a run writes it, naming one whole frame.
fn write_collection(run: &std::path::Path) {
    std::fs::create_dir_all(run.join("frames")).unwrap();
    std::fs::write(
        run.join("frames/ice_00000.vtu"),
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\"><UnstructuredGrid></UnstructuredGrid></VTKFile>\n",
    )
    .unwrap();
    std::fs::write(
        run.join("ice.pvd"),
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"1.0\">\n  <Collection>\n    <DataSet timestep=\"0\" file=\"frames/ice_00000.vtu\"/>\n  </Collection>\n</VTKFile>\n",
    )
    .unwrap();
}

/// `view` checks what its script will open: a run whose frames are gone, one of whose
/// frames is cut short, whose ice.pvd is not a collection or names a missing frame, is
/// refused naming the file (exit 2), and no script is written.
#[test]
fn view_refuses_frames_its_script_could_not_open() {
    let tmp = tempfile::tempdir().unwrap();
    type Damage = fn(&std::path::Path);
    let cases: [(&str, Damage, &str); 4] = [
        (
            "frames gone",
            |r| std::fs::remove_dir_all(r.join("frames")).unwrap(),
            "ice.pvd",
        ),
        (
            "frame cut",
            |r| {
                let f = r.join("frames/ice_00000.vtu");
                let b = std::fs::read(&f).unwrap();
                std::fs::write(&f, &b[..40]).unwrap();
            },
            "ice_00000.vtu",
        ),
        (
            "not XML",
            |r| std::fs::write(r.join("ice.pvd"), "garbage").unwrap(),
            "ice.pvd",
        ),
        (
            "missing frame",
            |r| {
                let p = r.join("ice.pvd");
                let t = std::fs::read_to_string(&p).unwrap();
                std::fs::write(&p, t.replace("ice_00000", "ice_00007")).unwrap();
            },
            "ice_00007.vtu",
        ),
    ];
    for (what, damage, named) in cases {
        let run = tmp.path().join(what.replace(' ', "_"));
        std::fs::create_dir_all(&run).unwrap();
        std::fs::copy("assets/scenes/quick.yaml", run.join("scene.yaml")).unwrap();
        write_collection(&run);
        let o = icemill(&["view", run.to_str().unwrap()]);
        assert!(o.status.success(), "{what}: whole: {}", text(&o.stderr));
        std::fs::remove_file(run.join("view.py")).unwrap();
        damage(&run);
        let o = icemill(&["view", run.to_str().unwrap()]);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{what}: {err}");
        assert!(err.contains(named), "{what}: {err}");
        assert!(!run.join("view.py").exists(), "{what}");
    }
}
