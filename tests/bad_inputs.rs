//! The hostile probe as a table: bad input of every kind a new user can give granshear (scene
//! fields, series files, checkpoints, specimens, suites, output paths, options, and peer
//! programs that fail, write half a log, hang or lose atoms), each with its expected exit code,
//! a fragment of the message, and, where something was there before, the check that it is still
//! there. No case may panic. Scene cases fail at validation; nothing here runs more physics than
//! a 300-particle preparation of a fraction of a second.
//!
//! The fake peers are small shell scripts given as `GRANSHEAR_LAMMPS`: test fixtures for the
//! failure handling of `granshear external` and `validate`, not stand-ins for LAMMPS physics.
//!
//! The disk-full and read-only cases mount a small tmpfs (root only); where mounting is refused
//! they are skipped with a note on stderr.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

const TINY: &str = r#"
name = "cli_tiny"
seed = 5
[particles]
count = 300
[preparation]
nu0 = 0.5
mu0 = 0.0
nu = 0.55
gas_time = 10.0
compression_time = 50.0
max_relax_time = 20.0
[shear]
rate = 1e-2
strain = 0.01
"#;

fn bin() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_granshear"))
}

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A check after the command; Err says what is wrong.
type After = Box<dyn Fn(&Path, &Output) -> Result<(), String>>;

/// One case: what to set up in a fresh directory, the command, what must come out.
struct Case {
    category: &'static str,
    name: String,
    /// Writes the inputs into the case directory.
    setup: Box<dyn Fn(&Path)>,
    /// Arguments; "{d}" is replaced by the case directory.
    args: Vec<String>,
    env: Vec<(String, String)>,
    code: i32,
    /// Each must appear in stderr.
    fragments: Vec<String>,
    /// None may appear in stderr (echoed file contents, repeated OS errors).
    absent: Vec<String>,
    /// Checks after the command (that nothing earlier was destroyed, ...); Err says what is wrong.
    after: After,
}

fn case(category: &'static str, name: impl Into<String>, args: &[&str], code: i32) -> Case {
    Case {
        category,
        name: name.into(),
        setup: Box::new(|_| {}),
        args: args.iter().map(|s| s.to_string()).collect(),
        env: vec![],
        code,
        fragments: vec![],
        absent: vec![],
        after: Box::new(|_, _| Ok(())),
    }
}

impl Case {
    fn setup(mut self, f: impl Fn(&Path) + 'static) -> Case {
        self.setup = Box::new(f);
        self
    }
    fn says(mut self, frags: &[&str]) -> Case {
        self.fragments.extend(frags.iter().map(|s| s.to_string()));
        self
    }
    fn never_says(mut self, frags: &[&str]) -> Case {
        self.absent.extend(frags.iter().map(|s| s.to_string()));
        self
    }
    fn env(mut self, k: &str, v: &str) -> Case {
        self.env.push((k.into(), v.into()));
        self
    }
    fn after(mut self, f: impl Fn(&Path, &Output) -> Result<(), String> + 'static) -> Case {
        self.after = Box::new(f);
        self
    }
}

fn write(p: &Path, text: &str) {
    if let Some(d) = p.parent() {
        std::fs::create_dir_all(d).unwrap();
    }
    std::fs::write(p, text).unwrap();
}

/// A finished run of TINY (seed 5) made once, copied into the cases that need one.
fn tiny_run() -> &'static Path {
    static RUN: OnceLock<PathBuf> = OnceLock::new();
    RUN.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("granshear-bad-inputs-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        write(&dir.join("tiny.toml"), TINY);
        let st = Command::new(bin())
            .args(["run", "tiny.toml", "--out", "run", "--quiet"])
            .current_dir(&dir)
            .output()
            .unwrap();
        assert!(
            st.status.success(),
            "{}",
            String::from_utf8_lossy(&st.stderr)
        );
        dir
    })
}

fn copy_run(to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(tiny_run().join("run")).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
    }
}

/// `after` check: these files hold exactly the bytes they held after `setup`.
fn unchanged(files: &'static [&'static str]) -> impl Fn(&Path, &Output) -> Result<(), String> {
    move |d, _| {
        for f in files {
            let now = std::fs::read(d.join(f)).map_err(|e| format!("{f}: {e}"))?;
            let before =
                std::fs::read(d.join(".before").join(f)).map_err(|e| format!("{f}: {e}"))?;
            if now != before {
                return Err(format!("{f} was changed"));
            }
        }
        Ok(())
    }
}

/// `after` check: nothing at `p` (relative to the case directory).
fn absent(p: &'static str) -> impl Fn(&Path, &Output) -> Result<(), String> {
    move |d, _| {
        if d.join(p).exists() {
            Err(format!("{p} was written"))
        } else {
            Ok(())
        }
    }
}

fn scene_case(name: &str, text: String, frags: &[&str]) -> Case {
    case(
        "scene",
        name,
        &["run", "{d}/s.toml", "--out", "{d}/out", "--quiet"],
        2,
    )
    .setup(move |d| write(&d.join("s.toml"), &text))
    .says(frags)
    .after(absent("out"))
}

fn tiny_with(from: &str, to: &str) -> String {
    assert!(TINY.contains(from), "{from}");
    TINY.replacen(from, to, 1)
}

fn scene_cases() -> Vec<Case> {
    let add = |section: &str, line: &str| {
        tiny_with(&format!("[{section}]"), &format!("[{section}]\n{line}"))
    };
    let sect = |section: &str, line: &str| {
        tiny_with(
            "[preparation]",
            &format!("[{section}]\n{line}\n[preparation]"),
        )
    };
    let t = |a: &str, b: &str| tiny_with(a, b);
    let mut v = vec![
        scene_case(
            "unknown field",
            add("preparation", "colour = 3"),
            &["colour"],
        ),
        scene_case(
            "empty name",
            t("name = \"cli_tiny\"", "name = \"\""),
            &["`name`", "non-empty"],
        ),
        scene_case(
            "name with a space",
            t("name = \"cli_tiny\"", "name = \"a b\""),
            &["`name`", "\"a b\""],
        ),
        scene_case(
            "one particle",
            t("count = 300", "count = 1"),
            &["particles.count", "2 ..= 10000000"],
        ),
        scene_case(
            "too many particles",
            t("count = 300", "count = 20000000"),
            &["particles.count", "20000000"],
        ),
        scene_case("negative count", t("count = 300", "count = -5"), &["count"]),
        scene_case(
            "zero diameter",
            add("particles", "diameter = 0.0"),
            &["particles.diameter", "> 0"],
        ),
        scene_case(
            "NaN diameter",
            add("particles", "diameter = nan"),
            &["particles.diameter", "NaN"],
        ),
        scene_case(
            "negative density",
            add("particles", "density = -1.0"),
            &["particles.density", "-1"],
        ),
        scene_case(
            "zero stiffness",
            sect("contact", "kn = 0.0"),
            &["contact.kn", "> 0"],
        ),
        scene_case(
            "infinite stiffness",
            sect("contact", "kn = inf"),
            &["contact.kn", "inf"],
        ),
        scene_case(
            "zero restitution",
            sect("contact", "en = 0.0"),
            &["contact.en", "(0, 1]"],
        ),
        scene_case(
            "restitution above 1",
            sect("contact", "en = 1.5"),
            &["contact.en", "1.5"],
        ),
        scene_case(
            "negative tangential restitution",
            sect("contact", "et = -0.1"),
            &["contact.et", "-0.1"],
        ),
        scene_case(
            "kt/kn above 10",
            sect("contact", "kt_over_kn = 11.0"),
            &["contact.kt_over_kn", "[0, 10]"],
        ),
        scene_case(
            "negative friction",
            sect("contact", "mu = -1.0"),
            &["contact.mu", "[0, 10]"],
        ),
        scene_case(
            "friction above 10",
            sect("contact", "mu = 11.0"),
            &["contact.mu", "11"],
        ),
        scene_case(
            "unknown contact option",
            sect("contact", "sliding = \"glue\""),
            &["glue"],
        ),
        scene_case(
            "unknown normal force",
            sect("contact", "normal = \"hertzian\""),
            &["contact.normal", "\"hertzian\"", "\"linear\"", "\"hertz\""],
        ),
        scene_case(
            "damped Hertzian spring",
            sect("contact", "normal = \"hertz\"\nen = 0.7"),
            &["contact.en", "0.7", "contact.normal = \"hertz\""],
        ),
        scene_case(
            "faults in a scene file",
            sect("faults", "no_tangent_projection = true"),
            &["`faults`", "--inject"],
        ),
        scene_case(
            "dt above the stability limit",
            sect("integration", "dt_over_tc = 0.5"),
            &["integration.dt_over_tc", "0.25"],
        ),
        scene_case(
            "zero dt",
            sect("integration", "dt_over_tc = 0.0"),
            &["integration.dt_over_tc"],
        ),
        scene_case(
            "zero skin",
            sect("integration", "skin = 0.0"),
            &["integration.skin", "(0, 2]"],
        ),
        scene_case(
            "skin above 2",
            sect("integration", "skin = 3.0"),
            &["integration.skin", "3"],
        ),
        scene_case(
            "zero threads",
            sect("integration", "threads = 0"),
            &["integration.threads", "1 ..= 256"],
        ),
        scene_case(
            "300 threads",
            sect("integration", "threads = 300"),
            &["integration.threads", "300"],
        ),
        scene_case(
            "zero nu0",
            t("nu0 = 0.5", "nu0 = 0.0"),
            &["preparation.nu0", "(0, 0.74)"],
        ),
        scene_case(
            "nu above random close packing",
            t("nu = 0.55", "nu = 0.8"),
            &["preparation.nu", "0.8"],
        ),
        scene_case(
            "nu0 above nu",
            t("nu0 = 0.5", "nu0 = 0.6"),
            &["preparation.nu0", "<= preparation.nu"],
        ),
        scene_case(
            "mu0 above 10",
            t("mu0 = 0.0", "mu0 = 20.0"),
            &["preparation.mu0", "20"],
        ),
        scene_case(
            "negative gas temperature",
            add("preparation", "gas_temperature = -1.0"),
            &["preparation.gas_temperature", ">= 0"],
        ),
        scene_case(
            "gas_time 1e300",
            t("gas_time = 10.0", "gas_time = 1e300"),
            &[
                "preparation.gas_time",
                "1e300",
                "at most 1e9 steps per stage",
            ],
        ),
        scene_case(
            "negative gas_time",
            t("gas_time = 10.0", "gas_time = -1.0"),
            &["preparation.gas_time", "-1"],
        ),
        scene_case(
            "compression_time 1e12",
            t("compression_time = 50.0", "compression_time = 1e12"),
            &[
                "preparation.compression_time",
                "1000000000000",
                "this value gives 3.091e13 steps",
            ],
        ),
        scene_case(
            "max_relax_time 1e300",
            t("max_relax_time = 20.0", "max_relax_time = 1e300"),
            &["preparation.max_relax_time", "1e300"],
        ),
        scene_case(
            "zero ke_threshold",
            add("preparation", "ke_threshold = 0.0"),
            &["preparation.ke_threshold", "> 0"],
        ),
        scene_case(
            "negative background damping",
            add("preparation", "background_damping = -1.0"),
            &["preparation.background_damping"],
        ),
        scene_case(
            "rate 1e-300",
            t("rate = 1e-2", "rate = 1e-300"),
            &[
                "shear.rate",
                "1e-300",
                "at most 1e9 shear steps",
                "this rate gives",
            ],
        ),
        scene_case(
            "rate 1e-9 at strain 1000",
            t("rate = 1e-2\nstrain = 0.01", "rate = 1e-9\nstrain = 1000.0"),
            &["shear.rate", "1e-9", "shear.strain = 1000"],
        ),
        scene_case(
            "rate above 1",
            t("rate = 1e-2", "rate = 2.0"),
            &["shear.rate", "[0, 1]"],
        ),
        scene_case(
            "negative rate",
            t("rate = 1e-2", "rate = -1e-3"),
            &["shear.rate", "-0.001"],
        ),
        scene_case(
            "strain above 1000",
            t("strain = 0.01", "strain = 1e4"),
            &["shear.strain", "[0, 1000]"],
        ),
        scene_case(
            "negative strain",
            t("strain = 0.01", "strain = -1.0"),
            &["shear.strain", "-1"],
        ),
        scene_case(
            "zero window",
            add("shear", "window = 0.0"),
            &["shear.window", "> 0"],
        ),
        scene_case(
            "sample interval above the window",
            add("shear", "window = 0.01\nsample_interval = 0.1"),
            &["shear.sample_interval", "(0, shear.window = 0.01]"],
        ),
        scene_case(
            "ten million samples",
            t(
                "rate = 1e-2\nstrain = 0.01",
                "rate = 1e-4\nstrain = 100.0\nwindow = 1e-6",
            ),
            &["shear.sample_interval", "at most 1e7 samples"],
        ),
        scene_case(
            "dump every 1e-9 of strain",
            sect("output", "dump_interval = 1e-9"),
            &["output.dump_interval", "1e-9", "particle rows"],
        ),
        scene_case(
            "negative dump interval",
            sect("output", "dump_interval = -1.0"),
            &["output.dump_interval", ">= 0"],
        ),
        scene_case(
            "zero wall thickness",
            add("shear", "wall_thickness = 0.0"),
            &["shear.wall_thickness"],
        ),
        scene_case(
            "negative wall exclusion",
            add("shear", "wall_exclusion = -1.0"),
            &["shear.wall_exclusion"],
        ),
        scene_case(
            "unknown driver",
            add("shear", "driver = \"conveyor\""),
            &["conveyor"],
        ),
        scene_case(
            "unknown start",
            add("shear", "start = \"sideways\""),
            &["sideways"],
        ),
        scene_case(
            "box too small for N",
            t("count = 300", "count = 10"),
            &["particles.count", "L >="],
        ),
        scene_case(
            "walls box too small",
            t("count = 300", "count = 60").replacen("[shear]", "[shear]\ndriver = \"walls\"", 1),
            &["particles.count", "walls"],
        ),
        scene_case("negative seed", t("seed = 5", "seed = -1"), &["seed"]),
        scene_case(
            "missing shear section",
            TINY.split("[shear]").next().unwrap().to_string(),
            &["shear"],
        ),
        scene_case("not TOML", "this is = = not toml\n".into(), &["s.toml"]),
        scene_case(
            "binary garbage",
            String::from_utf8_lossy(&[0x00, 0xff, 0x13, 0x37]).into_owned(),
            &["s.toml"],
        ),
    ];
    v.push(
        case(
            "scene",
            "missing scene file",
            &["run", "{d}/nope.toml", "--out", "{d}/out", "--quiet"],
            2,
        )
        .says(&["nope.toml", "cannot read"])
        .after(absent("out")),
    );
    v.push(
        case(
            "scene",
            "scene path is a directory",
            &["run", "{d}", "--out", "{d}/out", "--quiet"],
            2,
        )
        .says(&["cannot read"])
        .after(absent("out")),
    );
    v.push(
        case(
            "scene",
            "`scene` command on rate 1e-300",
            &["scene", "{d}/s.toml"],
            2,
        )
        .setup(|d| {
            write(
                &d.join("s.toml"),
                &tiny_with("rate = 1e-2", "rate = 1e-300"),
            )
        })
        .says(&["shear.rate", "1e-300"]),
    );
    v
}

/// A run directory with a finished series, and files to break.
fn series_cases() -> Vec<Case> {
    let cmp = ["compare", "{d}/a", "{d}/b"];
    let broken = |name: &str, series: &'static str, frags: &[&str]| {
        case("series", name, &cmp, 2)
            .setup(move |d| {
                copy_run(&d.join("b"));
                copy_run(&d.join("a"));
                write(&d.join("a/series.csv"), series);
            })
            .says(frags)
    };
    let header = granshear_series::COLUMNS.join(",");
    let header: &'static str = Box::leak(header.into_boxed_str());
    let with_rows =
        |rows: &str| -> &'static str { Box::leak(format!("{header}\n{rows}\n").into_boxed_str()) };
    vec![
        case("series", "missing run", &cmp, 2)
            .setup(|d| copy_run(&d.join("b")))
            .says(&["{d}/a"]),
        broken("empty series.csv", "", &["series.csv", "empty"]),
        broken("header only", with_rows("").trim_end(), &["series.csv"]),
        broken(
            "wrong header",
            "step,t,strain,Z\n0,0,0,4\n",
            &["series.csv", "header"],
        ),
        broken(
            "text in a number",
            with_rows("0,0,0,abc,0,0,0,0,0,0,0,0,0,0,0,0,0,0"),
            &["series.csv:2"],
        ),
        broken("row too short", with_rows("0,0,0"), &["series.csv:2"]),
        broken(
            "binary garbage",
            "\u{0}\u{1}\u{2}garbage\u{7f}",
            &["series.csv"],
        ),
        case("series", "garbage run.json", &cmp, 2)
            .setup(|d| {
                copy_run(&d.join("b"));
                copy_run(&d.join("a"));
                write(&d.join("a/run.json"), "{ not json");
            })
            .says(&["run.json", "invalid run metadata"]),
        case("series", "run directory without series.csv", &cmp, 2)
            .setup(|d| {
                copy_run(&d.join("b"));
                std::fs::create_dir_all(d.join("a")).unwrap();
            })
            .says(&["series.csv"]),
        case("series", "run.json of another format version", &cmp, 2)
            .setup(|d| {
                copy_run(&d.join("b"));
                copy_run(&d.join("a"));
                let t = std::fs::read_to_string(d.join("a/run.json")).unwrap();
                write(
                    &d.join("a/run.json"),
                    &t.replacen(
                        &format!("\"format_version\": {}", granshear_series::FORMAT_VERSION),
                        "\"format_version\": 99",
                        1,
                    ),
                );
            })
            .says(&["format_version 99"]),
    ]
}

fn checkpoint_cases() -> Vec<Case> {
    let run = ["run", "{d}/s.toml", "--out", "{d}/out", "--quiet"];
    vec![
        case("checkpoint", "garbage checkpoint.bin", &run, 2)
            .setup(|d| {
                write(&d.join("s.toml"), TINY);
                write(&d.join("out/checkpoint.bin"), "garbage");
                write(&d.join(".before/out/checkpoint.bin"), "garbage");
            })
            .says(&["checkpoint.bin"])
            .after(unchanged(&["out/checkpoint.bin"])),
        case("checkpoint", "empty checkpoint.bin", &run, 2)
            .setup(|d| {
                write(&d.join("s.toml"), TINY);
                write(&d.join("out/checkpoint.bin"), "");
            })
            .says(&["checkpoint.bin"]),
        case(
            "checkpoint",
            "--resume without a checkpoint",
            &[
                "run",
                "{d}/s.toml",
                "--out",
                "{d}/out",
                "--quiet",
                "--resume",
            ],
            2,
        )
        .setup(|d| write(&d.join("s.toml"), TINY))
        .says(&["checkpoint"]),
        case("checkpoint", "truncated checkpoint of a real run", &run, 2)
            .setup(|d| {
                write(&d.join("s.toml"), TINY);
                let st = Command::new(bin())
                    .args([
                        "run",
                        "s.toml",
                        "--out",
                        "out",
                        "--quiet",
                        "--stop-after",
                        "3",
                    ])
                    .current_dir(d)
                    .output()
                    .unwrap();
                assert!(
                    st.status.success(),
                    "{}",
                    String::from_utf8_lossy(&st.stderr)
                );
                let b = std::fs::read(d.join("out/checkpoint.bin")).unwrap();
                std::fs::write(d.join("out/checkpoint.bin"), &b[..b.len() / 2]).unwrap();
            })
            .says(&["checkpoint.bin"]),
        case(
            "checkpoint",
            "checkpoint of another thread count",
            &[
                "run",
                "{d}/s.toml",
                "--out",
                "{d}/out",
                "--quiet",
                "--threads",
                "2",
            ],
            2,
        )
        .setup(|d| {
            write(&d.join("s.toml"), TINY);
            let st = Command::new(bin())
                .args([
                    "run",
                    "s.toml",
                    "--out",
                    "out",
                    "--quiet",
                    "--stop-after",
                    "3",
                    "--threads",
                    "1",
                ])
                .current_dir(d)
                .output()
                .unwrap();
            assert!(
                st.status.success(),
                "{}",
                String::from_utf8_lossy(&st.stderr)
            );
        })
        .says(&["threads", "--fresh"])
        .after(|d, _| {
            if d.join("out/checkpoint.bin").is_file() {
                Ok(())
            } else {
                Err("the checkpoint was deleted".into())
            }
        }),
        case(
            "checkpoint",
            "garbage prepare checkpoint",
            &["prepare", "{d}/s.toml", "--out", "{d}/sp.json", "--quiet"],
            2,
        )
        .setup(|d| {
            write(&d.join("s.toml"), TINY);
            write(&d.join("sp.json.checkpoint.bin"), "garbage");
        })
        .says(&["checkpoint.bin"])
        .after(absent("sp.json")),
    ]
}

fn specimen_cases() -> Vec<Case> {
    let run = [
        "run",
        "{d}/s.toml",
        "--out",
        "{d}/out",
        "--quiet",
        "--specimen",
        "{d}/sp.json",
    ];
    let bad = |name: &str, text: String, frags: &[&str]| {
        case("specimen", name, &run, 2)
            .setup(move |d| {
                write(&d.join("s.toml"), TINY);
                write(&d.join("sp.json"), &text);
            })
            .says(frags)
            .never_says(&["invalid run metadata"])
            .after(absent("out"))
    };
    let real = || std::fs::read_to_string(tiny_run().join("run/specimen.json")).unwrap();
    let r = real();
    vec![
        bad(
            "garbage",
            "garbage".into(),
            &["sp.json", "invalid specimen file"],
        ),
        bad(
            "empty file",
            String::new(),
            &["sp.json", "invalid specimen file"],
        ),
        bad(
            "truncated",
            r[..r.len() / 2].to_string(),
            &["sp.json", "invalid specimen file"],
        ),
        bad(
            "other format version",
            r.replacen("\"format_version\":1", "\"format_version\":7", 1),
            &["sp.json", "format_version 7"],
        ),
        bad(
            "run.json given as specimen",
            std::fs::read_to_string(tiny_run().join("run/run.json")).unwrap(),
            &["sp.json", "invalid specimen file"],
        ),
        bad(
            "specimen of another particle count",
            std::fs::read_to_string(tiny_run().join("run/specimen.json")).unwrap(),
            &["specimen particles", "particles.count = 400"],
        )
        .setup(move |d| {
            write(&d.join("s.toml"), &tiny_with("count = 300", "count = 400"));
            write(&d.join("sp.json"), &real());
        }),
        case("specimen", "missing specimen", &run, 2)
            .setup(|d| write(&d.join("s.toml"), TINY))
            .says(&["sp.json"])
            .after(absent("out")),
        case(
            "specimen",
            "specimen path is a directory",
            &[
                "run",
                "{d}/s.toml",
                "--out",
                "{d}/out",
                "--quiet",
                "--specimen",
                "{d}",
            ],
            2,
        )
        .setup(|d| write(&d.join("s.toml"), TINY))
        .after(absent("out")),
        case(
            "specimen",
            "external from a garbage specimen",
            &[
                "external",
                "{d}/s.toml",
                "--code",
                "lammps",
                "--out",
                "{d}/out",
                "--quiet",
                "--from",
                "specimen",
                "--specimen",
                "{d}/sp.json",
            ],
            2,
        )
        .setup(|d| {
            write(&d.join("s.toml"), TINY);
            write(&d.join("sp.json"), "[1, 2, 3]");
            fake_peer(d, "exit 0");
        })
        .env("GRANSHEAR_LAMMPS", "{d}/fake-lmp")
        .says(&["sp.json", "invalid specimen file"])
        .after(absent("out")),
    ]
}

fn suite_cases() -> Vec<Case> {
    let validate = |file: &str| -> Vec<String> {
        vec![
            "validate".into(),
            "--no-peers".into(),
            "--jobs".into(),
            "1".into(),
            "--suite".into(),
            file.into(),
            "--cache".into(),
            "{d}/cache".into(),
            "--out".into(),
            "{d}/reports".into(),
            "--repo".into(),
            repo().display().to_string(),
        ]
    };
    let mk = |name: &str, suite: String, frags: &[&str]| {
        let mut c = case("suite", name, &[], 2)
            .setup(move |d| {
                write(&d.join("tiny.toml"), TINY);
                write(&d.join("suite.toml"), &suite);
            })
            .says(frags)
            .after(absent("reports"));
        c.args = validate("{d}/suite.toml");
        c
    };
    let base = "name = \"t\"\n[[scene]]\nfile = \"tiny.toml\"\ncodes = [\"granshear\"]\n";
    let expect = "[[expect]]\nscene = \"cli_tiny\"\ncode = \"granshear\"\nquantity = \"Z\"\nmin = 0.0\nmax = 10.0\n";
    let mut v = vec![
        mk(
            "no checks",
            base.into(),
            &["no checks", "[[compare]], [[expect]]"],
        ),
        mk(
            "not TOML",
            "garbage garbage\n".into(),
            &["not a suite file", "line 1"],
        ),
        mk(
            "no scenes",
            "name = \"t\"\n".into(),
            &["at least one [[scene]]"],
        ),
        mk(
            "missing scene file",
            format!("{}{expect}", base.replace("tiny.toml", "nope.toml")),
            &["scene[0].file", "nope.toml"],
        ),
        mk(
            "unknown field",
            format!("colour = 1\n{base}{expect}"),
            &["colour"],
        ),
        mk(
            "zero replicas",
            format!("{}replicas = 0\n{expect}", base),
            &["scene[0].replicas", "1 ..= 64"],
        ),
        mk(
            "expect names an unknown scene",
            format!(
                "{base}{}",
                expect.replace("scene = \"cli_tiny\"", "scene = \"nope\"")
            ),
            &["expect[0].scene", "nope"],
        ),
        mk(
            "unknown quantity",
            format!("{base}{}", expect.replace("\"Z\"", "\"colour\"")),
            &["expect[0].quantity", "colour"],
        ),
        mk(
            "unknown code",
            format!(
                "{}{expect}",
                base.replace("[\"granshear\"]", "[\"gromacs\"]")
            ),
            &["scene[0].codes", "gromacs"],
        ),
        mk(
            "zero peer timeout",
            format!("peer_timeout_s = 0.0\n{base}{expect}"),
            &["peer_timeout_s", "1 ..= 1e7"],
        ),
        mk(
            "bad suite name",
            format!("{}{expect}", base.replace("name = \"t\"", "name = \"a b\"")),
            &["`name`"],
        ),
        mk(
            "scene of the suite refused once, not twice",
            format!("{base}{expect}"),
            &["scene[0].file", "shear.rate", "1e-300"],
        )
        .setup(move |d| {
            write(
                &d.join("tiny.toml"),
                &tiny_with("rate = 1e-2", "rate = 1e-300"),
            );
            write(&d.join("suite.toml"), &format!("{base}{expect}"));
        })
        .after(|_, o| {
            let e = String::from_utf8_lossy(&o.stderr);
            match e.matches("is invalid").count() {
                1 => Ok(()),
                n => Err(format!("the scene's error is said {n} times")),
            }
        }),
    ];
    let mut c = case(
        "suite",
        "a system file as suite: contents not echoed",
        &[],
        2,
    )
    .says(&["not a suite file"])
    .never_says(&["root:", "/bin/"]);
    c.args = validate("/etc/passwd");
    v.push(c);
    let mut c = case("suite", "unknown tier name", &[], 2).says(&["--suite nosuch", "quick"]);
    c.args = validate("nosuch");
    v.push(c);
    let mut c = case("suite", "suite path is a directory", &[], 2).says(&["suite"]);
    c.args = validate("{d}/");
    v.push(c);
    v
}

fn output_cases() -> Vec<Case> {
    let run = ["run", "{d}/s.toml", "--out", "{d}/out", "--quiet"];
    let keep: &'static [&'static str] = &["out/run.json", "out/series.csv", "out/specimen.json"];
    let with_run = |scene: String| {
        move |d: &Path| {
            write(&d.join("s.toml"), &scene);
            copy_run(&d.join("out"));
            copy_run(&d.join(".before/out"));
        }
    };
    vec![
        case("output", "--out is a file", &run, 2)
            .setup(|d| {
                write(&d.join("s.toml"), TINY);
                write(&d.join("out"), "precious");
                write(&d.join(".before/out"), "precious");
            })
            .says(&["--out", "is a file, not a directory"])
            .after(unchanged(&["out"])),
        case(
            "output",
            "--out under a file",
            &["run", "{d}/s.toml", "--out", "{d}/f/sub", "--quiet"],
            2,
        )
        .setup(|d| {
            write(&d.join("s.toml"), TINY);
            write(&d.join("f"), "precious");
        })
        .says(&["--out", "cannot create the directory"]),
        case("output", "another seed's results", &run, 2)
            .setup(with_run(tiny_with("seed = 5", "seed = 6")))
            .says(&[
                "holds a granshear run of scene `cli_tiny` (seed 5",
                "(seed 6",
                "--force",
            ])
            .after(unchanged(keep)),
        case("output", "another scene's results", &run, 2)
            .setup(with_run(tiny_with(
                "name = \"cli_tiny\"",
                "name = \"other\"",
            )))
            .says(&["scene `cli_tiny`", "scene `other`", "--force"])
            .after(unchanged(keep)),
        case("output", "garbage run.json in --out", &run, 2)
            .setup(|d| {
                write(&d.join("s.toml"), TINY);
                write(&d.join("out/run.json"), "{ nope");
                write(&d.join(".before/out/run.json"), "{ nope");
            })
            .says(&["not usable run metadata", "--force"])
            .after(unchanged(&["out/run.json"])),
        case(
            "output",
            "--force replaces another seed's results",
            &[
                "run",
                "{d}/s.toml",
                "--out",
                "{d}/out",
                "--quiet",
                "--force",
            ],
            0,
        )
        .setup(with_run(tiny_with("seed = 5", "seed = 6")))
        .after(|d, _| {
            let m =
                granshear_series::read_meta(&d.join("out/run.json")).map_err(|e| e.to_string())?;
            if m.seed == 6 && m.complete {
                Ok(())
            } else {
                Err(format!(
                    "run.json: seed {}, complete {}",
                    m.seed, m.complete
                ))
            }
        }),
        case("output", "a rerun removes a stale dump", &run, 0)
            .setup(|d| {
                write(&d.join("s.toml"), TINY);
                copy_run(&d.join("out"));
                write(&d.join("out/dump.lammpstrj"), "ITEM: TIMESTEP\n0\n");
            })
            .after(absent("out/dump.lammpstrj")),
        case(
            "output",
            "a rerun stopped early leaves run.json incomplete",
            &[
                "run",
                "{d}/s.toml",
                "--out",
                "{d}/out",
                "--quiet",
                "--stop-in-preparation",
                "2",
            ],
            0,
        )
        .setup(|d| {
            write(&d.join("s.toml"), TINY);
            copy_run(&d.join("out"));
        })
        .after(|d, _| {
            let m =
                granshear_series::read_meta(&d.join("out/run.json")).map_err(|e| e.to_string())?;
            if m.complete {
                Err("run.json still says complete = true beside a new, unfinished run".into())
            } else {
                Ok(())
            }
        }),
        case(
            "output",
            "external into a granshear run",
            &[
                "external",
                "{d}/s.toml",
                "--code",
                "lammps",
                "--out",
                "{d}/out",
                "--quiet",
            ],
            2,
        )
        .setup(move |d| {
            with_run(TINY.to_string())(d);
            fake_peer(d, "exit 0");
        })
        .env("GRANSHEAR_LAMMPS", "{d}/fake-lmp")
        .says(&["holds a granshear run", "a lammps run", "--force"])
        .after(unchanged(keep)),
        case(
            "output",
            "prepare into a directory",
            &["prepare", "{d}/s.toml", "--out", "{d}", "--quiet"],
            2,
        )
        .setup(|d| write(&d.join("s.toml"), TINY))
        .says(&["is a directory, not a file"]),
        case(
            "output",
            "prepare over a file that is not a specimen",
            &["prepare", "{d}/s.toml", "--out", "{d}/notes.txt", "--quiet"],
            2,
        )
        .setup(|d| {
            write(&d.join("s.toml"), TINY);
            write(&d.join("notes.txt"), "my notes");
            write(&d.join(".before/notes.txt"), "my notes");
        })
        .says(&["not a specimen", "--force"])
        .after(unchanged(&["notes.txt"])),
        case(
            "output",
            "prepare over another seed's specimen",
            &["prepare", "{d}/s.toml", "--out", "{d}/sp.json", "--quiet"],
            2,
        )
        .setup(|d| {
            write(&d.join("s.toml"), &tiny_with("seed = 5", "seed = 9"));
            let sp = std::fs::read_to_string(tiny_run().join("run/specimen.json")).unwrap();
            write(&d.join("sp.json"), &sp);
            write(&d.join(".before/sp.json"), &sp);
        })
        .says(&["seed 5", "seed 9", "--force"])
        .after(unchanged(&["sp.json"])),
        case(
            "output",
            "--out in a directory that cannot be written",
            &["prepare", "{d}/s.toml", "--out", "/proc/sp.json", "--quiet"],
            2,
        )
        .setup(|d| write(&d.join("s.toml"), TINY))
        .says(&["--out /proc/sp.json"]),
    ]
}

fn option_cases() -> Vec<Case> {
    let run = |extra: &[&'static str]| -> Vec<&'static str> {
        let mut a = vec!["run", "{d}/s.toml", "--out", "{d}/out", "--quiet"];
        a.extend_from_slice(extra);
        a
    };
    let opt = |name: &str, extra: &[&'static str], frags: &[&str]| {
        case("option", name, &run(extra), 2)
            .setup(|d| write(&d.join("s.toml"), TINY))
            .says(frags)
            .after(absent("out"))
    };
    let validate = |extra: &[&str]| {
        let mut a: Vec<String> = [
            "validate",
            "--no-peers",
            "--suite",
            "{d}/suite.toml",
            "--cache",
            "{d}/cache",
            "--out",
            "{d}/reports",
            "--repo",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        a.push(repo().display().to_string());
        a.extend(extra.iter().map(|s| s.to_string()));
        a
    };
    let suite = |d: &Path| {
        write(&d.join("tiny.toml"), TINY);
        write(
            &d.join("suite.toml"),
            "name = \"t\"\n[[scene]]\nfile = \"tiny.toml\"\ncodes = [\"granshear\"]\n[[expect]]\nscene = \"cli_tiny\"\ncode = \"granshear\"\nquantity = \"Z\"\nmin = 0.0\nmax = 10.0\n",
        );
    };
    let vcase = |name: &str, extra: &[&str], frags: &[&str]| {
        let mut c = case("option", name, &[], 2)
            .setup(suite)
            .says(frags)
            .after(absent("reports"));
        c.args = validate(extra);
        c
    };
    let ext = |name: &str, extra: &[&str], frags: &[&str]| {
        let mut a = vec![
            "external",
            "{d}/s.toml",
            "--code",
            "lammps",
            "--out",
            "{d}/out",
            "--quiet",
        ];
        a.extend_from_slice(extra);
        case("option", name, &a, 2)
            .setup(|d| {
                write(&d.join("s.toml"), TINY);
                fake_peer(d, "exit 0");
            })
            .env("GRANSHEAR_LAMMPS", "{d}/fake-lmp")
            .says(frags)
            .after(absent("out"))
    };
    vec![
        opt(
            "--threads 0",
            &["--threads", "0"],
            &["--threads", "1 ..= 256"],
        ),
        opt(
            "--threads 1000",
            &["--threads", "1000"],
            &["--threads", "1000"],
        ),
        opt(
            "--checkpoint-every -1",
            &["--checkpoint-every=-1"],
            &["--checkpoint-every", "0.01 ..= 1e9"],
        ),
        opt(
            "--checkpoint-every 1e-9",
            &["--checkpoint-every", "1e-9"],
            &["--checkpoint-every", "1e-9", "0.01 ..= 1e9"],
        ),
        opt(
            "--checkpoint-every NaN",
            &["--checkpoint-every", "NaN"],
            &["--checkpoint-every", "NaN"],
        ),
        opt(
            "--checkpoint-every inf",
            &["--checkpoint-every", "inf"],
            &["--checkpoint-every", "inf"],
        ),
        opt(
            "--checkpoint-every text",
            &["--checkpoint-every", "soon"],
            &["soon"],
        ),
        case(
            "option",
            "prepare --checkpoint-every 1e-9",
            &[
                "prepare",
                "{d}/s.toml",
                "--out",
                "{d}/sp.json",
                "--quiet",
                "--checkpoint-every",
                "1e-9",
            ],
            2,
        )
        .setup(|d| write(&d.join("s.toml"), TINY))
        .says(&["--checkpoint-every", "0.01 ..= 1e9"])
        .after(absent("sp.json")),
        case(
            "option",
            "prepare --threads 0",
            &[
                "prepare",
                "{d}/s.toml",
                "--out",
                "{d}/sp.json",
                "--quiet",
                "--threads",
                "0",
            ],
            2,
        )
        .setup(|d| write(&d.join("s.toml"), TINY))
        .says(&["--threads"])
        .after(absent("sp.json")),
        ext(
            "--peer-timeout 0",
            &["--peer-timeout", "0"],
            &["--peer-timeout", "1 ..= 1e7"],
        ),
        ext(
            "--peer-timeout NaN",
            &["--peer-timeout", "NaN"],
            &["--peer-timeout"],
        ),
        ext(
            "--from specimen without --specimen",
            &["--from", "specimen"],
            &["--from specimen needs --specimen"],
        ),
        ext(
            "--specimen with --from gas",
            &["--specimen", "{d}/s.toml"],
            &["--specimen is only used with --from specimen"],
        ),
        vcase(
            "validate --jobs 0",
            &["--jobs", "0"],
            &["--jobs", "1 ..= 256"],
        ),
        vcase(
            "validate --checkpoint-every 1e-9",
            &["--checkpoint-every", "1e-9"],
            &["--checkpoint-every", "0.01 ..= 1e9"],
        ),
        vcase(
            "validate --peer-timeout 0",
            &["--peer-timeout", "0"],
            &["--peer-timeout", "1 ..= 1e7"],
        ),
    ]
}

/// A fake `lmp` in the case directory running `body` (in the run directory, as the real one).
fn fake_peer(d: &Path, body: &str) {
    let f = d.join("fake-lmp");
    write(
        &f,
        &format!(
            "#!/bin/sh\nif [ \"$3\" = \"-h\" ]; then echo 'Large-scale Atomic/Molecular Massively Parallel Simulator - 29 Sep 2021'; exit 0; fi\n{body}\n"
        ),
    );
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&f, std::fs::Permissions::from_mode(0o755)).unwrap();
}

/// Whether process `pid` still runs (a zombie waiting for its reaper does not).
fn alive(pid: i32) -> bool {
    std::fs::read_to_string(format!("/proc/{pid}/stat"))
        .map(|st| {
            let state = st.rsplit(')').next().unwrap_or("").trim_start();
            !state.starts_with('Z') && !state.starts_with('X')
        })
        .unwrap_or(false)
}

/// `after` check: the pids the fake wrote into `pids` (case directory) are all gone.
fn no_orphans(d: &Path, _: &Output) -> Result<(), String> {
    let text = std::fs::read_to_string(d.join("pids")).map_err(|e| format!("pids: {e}"))?;
    std::thread::sleep(Duration::from_millis(200));
    for p in text.split_whitespace() {
        let pid: i32 = p.parse().map_err(|_| format!("pid {p:?}"))?;
        if alive(pid) {
            return Err(format!("process {pid} of the fake peer outlived granshear"));
        }
    }
    Ok(())
}

const LOG_HEAD: &str = "LAMMPS (29 Sep 2021 - Update 2)\nGRANSHEAR_SHEAR_BEGIN\nStep v_Z v_C v_p v_T v_sxx v_syy v_szz v_sxy v_sxz v_syz v_ekin v_ovl v_kep\n0 0 0 1e-5 1e-5 1e-5 1e-5 1e-5 0 0 0 1e-5 0 1e-5\n";

fn peer_cases() -> Vec<Case> {
    let ext = [
        "external",
        "{d}/s.toml",
        "--code",
        "lammps",
        "--out",
        "{d}/out",
        "--quiet",
    ];
    let peer = |name: &str, body: String, extra: &[&str], frags: &[&str]| {
        let mut a = ext.to_vec();
        a.extend_from_slice(extra);
        case("peer", name, &a, 2)
            .setup(move |d| {
                write(&d.join("s.toml"), TINY);
                fake_peer(d, &body);
            })
            .env("GRANSHEAR_LAMMPS", "{d}/fake-lmp")
            .says(frags)
    };
    vec![
        peer(
            "exits 1 with a message",
            "echo 'ERROR: Unknown command: bogus (src/input.cpp:232)' >&2\nexit 1".into(),
            &[],
            &["exited with exit status: 1", "last lines of", "screen.txt", "Unknown command: bogus"],
        )
        .never_says(&["log ends before the shear\n"]),
        peer(
            "writes half a log and exits 0",
            format!("printf '{}' > log.lammps\nexit 0", LOG_HEAD.replace('\n', "\\n")),
            &[],
            &["log.lammps", "partial series with 1 rows", "last lines of"],
        )
        .after(|d, _| {
            let m = granshear_series::read_meta(&d.join("out/run.json")).map_err(|e| e.to_string())?;
            if m.complete {
                Err("a half log gave complete = true".into())
            } else {
                Ok(())
            }
        }),
        peer(
            "reports lost atoms",
            format!(
                "printf '{}ERROR: Lost atoms: original 300 current 299 (src/thermo.cpp:481)\\n' > log.lammps\nexit 1",
                LOG_HEAD.replace('\n', "\\n")
            ),
            &[],
            &["Lost atoms", "exit status: 1", "log.lammps:5"],
        ),
        peer(
            "hangs: stopped at --peer-timeout",
            "sleep 300 &\necho $$ $! > ../pids\necho 'fake lmp waiting'\nwait".into(),
            &["--peer-timeout", "1"],
            &["time limit of 1 s", "process group was killed", "fake lmp waiting"],
        )
        .after(no_orphans),
        peer(
            "killed by a signal of its own",
            "kill -9 $$".into(),
            &[],
            &["signal: 9"],
        ),
        peer("not installed", String::new(), &[], &["lammps is not installed", "GRANSHEAR_LAMMPS"])
            .env("GRANSHEAR_LAMMPS", "{d}/no-such-lmp"),
        peer("not executable", String::new(), &[], &["cannot start"]).setup(|d| {
            write(&d.join("s.toml"), TINY);
            write(&d.join("fake-lmp"), "not a program");
        }),
        peer(
            "a scene the peer cannot run",
            "exit 0".into(),
            &[],
            &["contact.coulomb_normal", "lammps supports"],
        )
        .setup(|d| {
            write(&d.join("s.toml"), &tiny_with("[preparation]", "[contact]\ncoulomb_normal = \"elastic\"\n[preparation]"));
            fake_peer(d, "exit 0");
        })
        .after(absent("out")),
        peer(
            "a Hertzian scene",
            "exit 0".into(),
            &[],
            &["contact.normal", "\"hertz\"", "gran/hooke/history is the linear spring"],
        )
        .setup(|d| {
            write(&d.join("s.toml"), &tiny_with("[preparation]", "[contact]\nnormal = \"hertz\"\nen = 1.0\n[preparation]"));
            fake_peer(d, "exit 0");
        })
        .after(absent("out")),
    ]
}

/// Run one case; Err says what went wrong.
fn run_case(c: &Case) -> Result<(), String> {
    let dir = tempfile::tempdir().map_err(|e| e.to_string())?;
    let d = dir.path();
    (c.setup)(d);
    let sub = |s: &str| s.replace("{d}", &d.display().to_string());
    let mut cmd = Command::new(bin());
    cmd.current_dir(d).args(c.args.iter().map(|a| sub(a)));
    for (k, v) in &c.env {
        cmd.env(k, sub(v));
    }
    let o = cmd.output().map_err(|e| e.to_string())?;
    let err = String::from_utf8_lossy(&o.stderr);
    let mut problems = Vec::new();
    if err.contains("panicked") {
        problems.push("panicked".to_string());
    }
    if o.status.code() != Some(c.code) {
        problems.push(format!("exit {:?}, expected {}", o.status.code(), c.code));
    }
    for f in &c.fragments {
        if !err.contains(&sub(f)) {
            problems.push(format!("no {f:?} in the message"));
        }
    }
    for f in &c.absent {
        if err.contains(f.as_str()) {
            problems.push(format!("{f:?} in the message"));
        }
    }
    if err.lines().any(|l| l.matches("(os error").count() > 1) {
        problems.push("an OS error said twice".into());
    }
    if let Err(e) = (c.after)(d, &o) {
        problems.push(e);
    }
    if problems.is_empty() {
        Ok(())
    } else {
        Err(format!(
            "{}\n    stderr: {}",
            problems.join("; "),
            err.trim()
        ))
    }
}

fn run_table(cases: Vec<Case>) {
    let t0 = Instant::now();
    let n = cases.len();
    let failed: Vec<String> = cases
        .iter()
        .filter_map(|c| {
            run_case(c)
                .err()
                .map(|e| format!("[{}] {}: {e}", c.category, c.name))
        })
        .collect();
    eprintln!(
        "{}: {} cases, {} pass, in {:.1} s",
        cases.first().map(|c| c.category).unwrap_or("-"),
        n,
        n - failed.len(),
        t0.elapsed().as_secs_f64()
    );
    assert!(
        failed.is_empty(),
        "{} of {n} cases failed:\n{}",
        failed.len(),
        failed.join("\n")
    );
}

#[test]
fn scene_fields() {
    run_table(scene_cases());
}

#[test]
fn series_files() {
    run_table(series_cases());
}

#[test]
fn checkpoints() {
    run_table(checkpoint_cases());
}

#[test]
fn specimens() {
    run_table(specimen_cases());
}

#[test]
fn suites() {
    run_table(suite_cases());
}

#[test]
fn output_paths() {
    run_table(output_cases());
}

#[test]
fn options() {
    run_table(option_cases());
}

#[test]
fn fake_peers() {
    run_table(peer_cases());
}

/// SIGTERM to granshear while its peer hangs: the peer's whole group is ended, granshear reports
/// the signal and exits 2 within seconds, and no process of the peer is left.
#[test]
fn sigterm_ends_a_hanging_peer() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write(&d.join("s.toml"), TINY);
    fake_peer(d, "sleep 300 &\necho $$ $! > ../pids\nwait");
    let mut child = Command::new(bin())
        .args([
            "external", "s.toml", "--code", "lammps", "--out", "out", "--quiet",
        ])
        .current_dir(d)
        .env("GRANSHEAR_LAMMPS", d.join("fake-lmp"))
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while !d.join("pids").is_file() && t0.elapsed() < Duration::from_secs(20) {
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(100));
    // SAFETY: sends SIGTERM to the granshear process this test started.
    unsafe {
        libc_kill(child.id() as i32, 15);
    }
    let t1 = Instant::now();
    let o = {
        let st = child.wait().unwrap();
        let mut err = String::new();
        use std::io::Read;
        child
            .stderr
            .take()
            .unwrap()
            .read_to_string(&mut err)
            .unwrap();
        (st, err)
    };
    let stop = t1.elapsed();
    assert_eq!(o.0.code(), Some(2), "{}", o.1);
    assert!(
        o.1.contains("SIGTERM") && o.1.contains("process group was killed"),
        "{}",
        o.1
    );
    assert!(stop < Duration::from_secs(5), "{stop:?}");
    let fake = Output {
        status: o.0,
        stdout: vec![],
        stderr: vec![],
    };
    no_orphans(d, &fake).unwrap();
}

extern "C" {
    #[link_name = "kill"]
    fn libc_kill(pid: i32, sig: i32) -> i32;
}

/// Mount a small tmpfs (root only); None where mounting is refused.
fn small_tmpfs(at: &Path, opts: &str) -> Option<()> {
    std::fs::create_dir_all(at).ok()?;
    let st = Command::new("mount")
        .args(["-t", "tmpfs", "-o", opts, "tmpfs"])
        .arg(at)
        .stderr(std::process::Stdio::null())
        .status()
        .ok()?;
    st.success().then_some(())
}

fn umount(at: &Path) {
    let _ = Command::new("umount").arg(at).status();
}

/// A full disk (a 64 KiB tmpfs): the run fails with the OS's reason, said once, exit 2, no
/// panic, and the file already on that disk is intact. A read-only mount: refused before any
/// work. Skipped where a tmpfs cannot be mounted, except under CI (env `CI` set).
#[test]
fn disk_full_and_read_only() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write(&d.join("s.toml"), TINY);
    let full = d.join("full");
    if small_tmpfs(&full, "size=64k").is_none() {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI is set but a tmpfs cannot be mounted for the disk-full case (.ci/run runs as root)"
        );
        eprintln!("skipping the disk-full case: mounting a tmpfs is not allowed here");
        return;
    }
    std::fs::write(full.join("keep.txt"), "precious").unwrap();
    let o = Command::new(bin())
        .args(["run", "s.toml", "--out", "full/run", "--quiet"])
        .current_dir(d)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    let kept = std::fs::read_to_string(full.join("keep.txt")).unwrap_or_default();
    umount(&full);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("No space left on device"), "{err}");
    assert_eq!(err.matches("(os error 28)").count(), 1, "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(kept, "precious");

    let ro = d.join("ro");
    if small_tmpfs(&ro, "ro,size=64k").is_none() {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI is set but a tmpfs cannot be mounted for the read-only case (.ci/run runs as root)"
        );
        eprintln!("skipping the read-only case: mounting a tmpfs is not allowed here");
        return;
    }
    let t0 = Instant::now();
    let o = Command::new(bin())
        .args(["run", "s.toml", "--out", "ro/run", "--quiet"])
        .current_dir(d)
        .output()
        .unwrap();
    umount(&ro);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--out ro/run") && err.contains("Read-only file system"),
        "{err}"
    );
    assert_eq!(err.matches("(os error 30)").count(), 1, "{err}");
    assert!(
        t0.elapsed() < Duration::from_secs(2),
        "refused after {:?}",
        t0.elapsed()
    );
}
