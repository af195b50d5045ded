//! The bad-input corpus: every case of `tests/corpus/cases.toml` run through the `flowbot`
//! binary as a user would, checking its exit status, the words its error must contain, and the
//! files it must leave unchanged or must not create.
//!
//! A case's inputs are written into a fresh folder (`{tmp}` in its arguments): a scene TOML made
//! from the embedded default with some fields replaced (`scene`), files given inline (`files`),
//! and a few generated ones (`generate`: a long URDF
//! chain, the shipped weights truncated or with a metadata entry replaced). `limit_as_mib` runs
//! the command under an address-space limit (`ulimit -v`), to show the largest sizes end in an
//! error, not an abort. Every case is also checked for a panic (exit status 101 or a panic
//! message), a hang (more than `TIMEOUT`) and a silent success (exit 0 where an error was
//! expected); the summary line counts each.

use std::collections::BTreeMap;
use std::io::BufReader;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use serde::Deserialize;

/// The longest a case may run.
const TIMEOUT: Duration = Duration::from_secs(120);

/// Where the command's standard output goes.
#[derive(Debug, Clone, Copy, Default, Deserialize, PartialEq)]
#[serde(rename_all = "snake_case")]
enum StdoutMode {
    /// Captured (the default).
    #[default]
    Capture,
    /// `/dev/full`: every write fails with "no space left on device".
    Full,
    /// A pipe whose reader has gone before the command writes (what `| head -1` becomes once
    /// `head` has its line; closed from the start, so that every run sees it).
    Closed,
}

/// One case of the corpus.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Case {
    /// Unique name.
    name: String,
    /// Which input surface it exercises (for the summary).
    surface: String,
    /// Arguments of `flowbot`; `{tmp}` and `{weights}` (the shipped weights) are replaced.
    args: Vec<String>,
    /// A scene TOML written to `{tmp}/scene.toml`: the embedded default with these dotted keys
    /// replaced (values are TOML).
    #[serde(default)]
    scene: BTreeMap<String, toml::Value>,
    /// Files written into `{tmp}` before the command: name → text (placeholders replaced).
    #[serde(default)]
    files: BTreeMap<String, String>,
    /// Generated files: name → recipe (`urdf_chain N`, `weights_truncated BYTES`,
    /// `weights_metadata KEY JSON`, `weights_config_field FIELD JSON`, `model_config FIELD JSON`,
    /// `weights_tensor_offsets BEGIN END`, `bytes HEX`).
    #[serde(default)]
    generate: BTreeMap<String, String>,
    /// Expected exit status.
    exit: i32,
    /// Words the standard error must contain (placeholders replaced).
    #[serde(default)]
    words: Vec<String>,
    /// Words the standard error must not contain.
    #[serde(default)]
    not_words: Vec<String>,
    /// Files under `{tmp}` that must be byte for byte the same after the command.
    #[serde(default)]
    unchanged: Vec<String>,
    /// Paths under `{tmp}` that must not exist after the command.
    #[serde(default)]
    absent: Vec<String>,
    /// Address-space limit [MiB] (0: none).
    #[serde(default)]
    limit_as_mib: u64,
    /// Where standard output goes.
    #[serde(default)]
    stdout: StdoutMode,
}

#[derive(Debug, Deserialize)]
struct Corpus {
    case: Vec<Case>,
}

/// What went wrong with one case.
#[derive(Debug, Default)]
struct Outcome {
    failures: Vec<String>,
    panicked: bool,
    hung: bool,
    silent_success: bool,
}

fn corpus_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/corpus")
}

fn shipped_weights() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../controller/flowprojnet/weights/flowprojnet.safetensors")
}

fn fill(s: &str, tmp: &Path) -> String {
    s.replace("{tmp}", &tmp.display().to_string())
        .replace("{weights}", &shipped_weights().display().to_string())
}

/// The embedded default scene with `patch`'s dotted keys replaced.
fn scene_toml(default: &str, patch: &BTreeMap<String, toml::Value>) -> String {
    let mut doc: toml::Table = default.parse().expect("the default scene parses");
    for (key, value) in patch {
        let mut parts: Vec<&str> = key.split('.').collect();
        let last = parts.pop().expect("a key");
        let mut table = &mut doc;
        for p in parts {
            table = table
                .entry(p)
                .or_insert_with(|| toml::Value::Table(toml::Table::new()))
                .as_table_mut()
                .unwrap_or_else(|| panic!("{key}: {p} is not a table"));
        }
        table.insert(last.to_string(), value.clone());
    }
    toml::to_string(&doc).expect("a patched scene serialises")
}

/// The safetensors header of `bytes` (length, JSON) and the data after it.
fn split_safetensors(bytes: &[u8]) -> (serde_json::Value, &[u8]) {
    let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    let header = serde_json::from_slice(&bytes[8..8 + n]).expect("the shipped header parses");
    (header, &bytes[8 + n..])
}

fn join_safetensors(header: &serde_json::Value, data: &[u8]) -> Vec<u8> {
    let text = serde_json::to_vec(header).unwrap();
    let mut out = (text.len() as u64).to_le_bytes().to_vec();
    out.extend_from_slice(&text);
    out.extend_from_slice(data);
    out
}

/// A generated input file.
fn generate(recipe: &str) -> Vec<u8> {
    let (kind, rest) = recipe.split_once(' ').unwrap_or((recipe, ""));
    let weights = || std::fs::read(shipped_weights()).expect("the shipped weights");
    match kind {
        "urdf_chain" => {
            let n: usize = rest.trim().parse().expect("a link count");
            let mut s = String::from("<robot name=\"chain\">\n<link name=\"l0\"/>\n");
            for i in 1..=n {
                s += &format!(
                    "<link name=\"l{i}\"><visual><geometry><box size=\"0.01 0.01 0.01\"/></geometry></visual></link>\n\
                     <joint name=\"j{i}\" type=\"revolute\"><parent link=\"l{}\"/><child link=\"l{i}\"/>\
                     <origin xyz=\"0 0 0.01\"/><axis xyz=\"0 0 1\"/><limit lower=\"0\" upper=\"1\"/></joint>\n",
                    i - 1
                );
            }
            s += "</robot>\n";
            s.into_bytes()
        }
        "weights_truncated" => {
            let n: usize = rest.trim().parse().expect("a byte count");
            weights()[..n].to_vec()
        }
        "weights_metadata" => {
            let (key, value) = rest.split_once(' ').expect("KEY VALUE");
            let bytes = weights();
            let (mut header, data) = split_safetensors(&bytes);
            header["__metadata__"][key] = serde_json::Value::String(value.to_string());
            join_safetensors(&header, data)
        }
        "weights_config_field" => {
            let (field, value) = rest.split_once(' ').expect("FIELD JSON");
            let bytes = weights();
            let (mut header, data) = split_safetensors(&bytes);
            let cfg_text = header["__metadata__"]["model_config"]
                .as_str()
                .expect("model_config metadata")
                .to_string();
            let mut cfg: serde_json::Value = serde_json::from_str(&cfg_text).unwrap();
            let mut target = &mut cfg;
            let parts: Vec<&str> = field.split('.').collect();
            for p in &parts[..parts.len() - 1] {
                target = &mut target[*p];
            }
            target[parts[parts.len() - 1]] = serde_json::from_str(value).expect("a JSON value");
            header["__metadata__"]["model_config"] = serde_json::Value::String(cfg.to_string());
            join_safetensors(&header, data)
        }
        "model_config" => {
            // The shipped weights' model configuration (JSON) with FIELD replaced.
            let (field, value) = rest.split_once(' ').expect("FIELD JSON");
            let bytes = weights();
            let (header, _) = split_safetensors(&bytes);
            let text = header["__metadata__"]["model_config"].as_str().unwrap();
            let mut cfg: serde_json::Value = serde_json::from_str(text).unwrap();
            cfg[field] = serde_json::from_str(value).expect("a JSON value");
            cfg.to_string().into_bytes()
        }
        "weights_tensor_offsets" => {
            // The first tensor's data offsets replaced by "BEGIN END".
            let bytes = weights();
            let (mut header, data) = split_safetensors(&bytes);
            let name = header
                .as_object()
                .unwrap()
                .keys()
                .find(|k| *k != "__metadata__")
                .unwrap()
                .clone();
            let v: Vec<u64> = rest
                .split_whitespace()
                .map(|x| x.parse().unwrap())
                .collect();
            header[&name]["data_offsets"] = serde_json::json!(v);
            join_safetensors(&header, data)
        }
        "bytes" => rest
            .split_whitespace()
            .map(|h| u8::from_str_radix(h, 16).expect("hex bytes"))
            .collect(),
        other => panic!("unknown recipe {other}"),
    }
}

fn flowbot() -> Command {
    Command::new(env!("CARGO_BIN_EXE_flowbot"))
}

/// Run one case in its own folder under `root`.
fn run_case(case: &Case, root: &Path, default_scene: &str) -> Outcome {
    let tmp = root.join(&case.name);
    let _ = std::fs::remove_dir_all(&tmp);
    std::fs::create_dir_all(&tmp).unwrap();
    if !case.scene.is_empty() {
        std::fs::write(
            tmp.join("scene.toml"),
            scene_toml(default_scene, &case.scene),
        )
        .unwrap();
    }
    let put = |name: &str, bytes: &[u8]| {
        let p = tmp.join(name);
        if let Some(d) = p.parent() {
            std::fs::create_dir_all(d).unwrap();
        }
        std::fs::write(p, bytes).unwrap();
    };
    for (name, text) in &case.files {
        if name.ends_with('/') {
            std::fs::create_dir_all(tmp.join(name)).unwrap();
        } else {
            put(name, fill(text, &tmp).as_bytes());
        }
    }
    for (name, recipe) in &case.generate {
        put(name, &generate(recipe));
    }
    let before: Vec<Option<Vec<u8>>> = case
        .unchanged
        .iter()
        .map(|f| std::fs::read(tmp.join(f)).ok())
        .collect();

    let args: Vec<String> = case.args.iter().map(|a| fill(a, &tmp)).collect();
    let mut cmd = if case.limit_as_mib > 0 {
        let mut c = Command::new("sh");
        c.arg("-c")
            .arg(format!(
                "ulimit -v {} && exec \"$0\" \"$@\"",
                case.limit_as_mib * 1024
            ))
            .arg(env!("CARGO_BIN_EXE_flowbot"))
            .args(&args);
        c
    } else {
        let mut c = flowbot();
        c.args(&args);
        c
    };
    cmd.current_dir(&tmp)
        .env("RUST_BACKTRACE", "0")
        .env("RUST_LIB_BACKTRACE", "0")
        .stdin(Stdio::null())
        .stderr(Stdio::piped());
    match case.stdout {
        StdoutMode::Capture => {
            cmd.stdout(Stdio::piped());
        }
        StdoutMode::Closed => {
            let (reader, writer) = std::io::pipe().expect("a pipe");
            drop(reader);
            cmd.stdout(writer);
        }
        StdoutMode::Full => {
            cmd.stdout(
                std::fs::OpenOptions::new()
                    .write(true)
                    .open("/dev/full")
                    .unwrap(),
            );
        }
    }
    let start = Instant::now();
    let mut child = cmd.spawn().expect("flowbot starts");
    // Standard output is read (and dropped) so that a long output never blocks the command.
    let stdout = child.stdout.take();
    let reader = std::thread::spawn(move || {
        if let Some(out) = stdout {
            let _ = std::io::copy(&mut BufReader::new(out), &mut std::io::sink());
        }
    });
    let stderr = child.stderr.take().unwrap();
    let err_reader = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = std::io::Read::read_to_string(&mut BufReader::new(stderr), &mut s);
        s
    });
    let mut out = Outcome::default();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break Some(s);
        }
        if start.elapsed() > TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let _ = reader.join();
    let stderr = err_reader.join().unwrap_or_default();
    let Some(status) = status else {
        out.hung = true;
        out.failures
            .push(format!("did not finish in {} s", TIMEOUT.as_secs()));
        return out;
    };
    let code = status.code().unwrap_or_else(|| {
        use std::os::unix::process::ExitStatusExt;
        128 + status.signal().unwrap_or(0)
    });
    if code == 101 || stderr.contains("panicked") {
        out.panicked = true;
        out.failures.push("panicked".into());
    }
    if code == 0 && case.exit != 0 {
        out.silent_success = true;
    }
    if code != case.exit {
        out.failures
            .push(format!("exit status {code}, expected {}", case.exit));
    }
    for w in &case.words {
        let w = fill(w, &tmp);
        if !stderr.contains(&w) {
            out.failures.push(format!("error lacks {w:?}"));
        }
    }
    for w in &case.not_words {
        if stderr.contains(w.as_str()) {
            out.failures.push(format!("error contains {w:?}"));
        }
    }
    for (f, b) in case.unchanged.iter().zip(before) {
        if std::fs::read(tmp.join(f)).ok() != b {
            out.failures.push(format!("{f} changed"));
        }
    }
    for f in &case.absent {
        if tmp.join(f).exists() {
            out.failures.push(format!("{f} was created"));
        }
    }
    if !out.failures.is_empty() {
        out.failures.push(format!("stderr: {}", stderr.trim()));
    }
    out
}

#[test]
fn when_the_bad_input_corpus_is_run_expect_every_case_to_fail_as_listed() {
    let text = std::fs::read_to_string(corpus_dir().join("cases.toml")).unwrap();
    let corpus: Corpus = toml::from_str(&text).expect("cases.toml parses");
    let mut names: Vec<&str> = corpus.case.iter().map(|c| c.name.as_str()).collect();
    names.sort();
    let n = names.len();
    names.dedup();
    assert_eq!(names.len(), n, "case names must be unique");
    assert!(n >= 80, "the corpus holds {n} cases, fewer than 80");
    let default_scene = flowbot().arg("config").output().unwrap();
    assert!(default_scene.status.success());
    let default_scene = String::from_utf8(default_scene.stdout).unwrap();
    let root = std::env::temp_dir().join(format!("flowbot-corpus-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    // Two workers: the machines this runs on have two cores.
    let next = std::sync::atomic::AtomicUsize::new(0);
    let results: Vec<(usize, Outcome)> = std::thread::scope(|s| {
        let workers: Vec<_> = (0..2)
            .map(|_| {
                s.spawn(|| {
                    let mut mine = Vec::new();
                    loop {
                        let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                        let Some(case) = corpus.case.get(i) else {
                            break;
                        };
                        mine.push((i, run_case(case, &root, &default_scene)));
                    }
                    mine
                })
            })
            .collect();
        workers
            .into_iter()
            .flat_map(|w| w.join().unwrap())
            .collect()
    });
    let mut by_surface: BTreeMap<&str, (usize, usize)> = BTreeMap::new();
    let (mut panics, mut hangs, mut silent, mut failed) = (0, 0, 0, Vec::new());
    for (i, o) in &results {
        let case = &corpus.case[*i];
        let e = by_surface.entry(case.surface.as_str()).or_default();
        e.0 += 1;
        panics += o.panicked as usize;
        hangs += o.hung as usize;
        silent += o.silent_success as usize;
        if o.failures.is_empty() {
            e.1 += 1;
        } else {
            failed.push(format!("{}: {}", case.name, o.failures.join("; ")));
        }
    }
    for (surface, (cases, passed)) in &by_surface {
        println!("corpus surface {surface:<22} {passed}/{cases} cases pass");
    }
    println!(
        "corpus: {n} cases, {} passed, {panics} panics, {hangs} hangs, {silent} silent successes",
        n - failed.len()
    );
    let _ = std::fs::remove_dir_all(&root);
    assert!(
        failed.is_empty(),
        "{} of {n} cases failed:\n{}",
        failed.len(),
        failed.join("\n")
    );
}
