//! Link settings of the `robot-node` binary, which runs once per robot: what
//! each process maps of it is what a host of many robots pays for.
//!
//! On x86-64 Linux with glibc and rustc's own linker (lld, the default since
//! Rust 1.90), a release build of `robot-node`:
//! - places the functions of `robot-node/code-order.txt` (the ones a robot
//!   runs, written by `scripts/code-order`) at the start of its code, so
//!   that a process maps about 3 MB of code instead of 9 MB: a linker
//!   script gathers those functions into `.text.hot`, before `.text`, and
//!   lld's symbol ordering file puts them hottest first (`order_files`);
//! - packs its relative relocations (`-z pack-relative-relocs`, DT_RELR),
//!   when the C library is glibc 2.36 or newer, which reads them: the
//!   0.9 MB table every process reads at start becomes a few kB.
//!
//! Anything else (another target, a linker set by the user, an older rustc
//! or glibc, a debug build, or `COVERAGE_CODE_ORDER=0`) links as before.
//! Neither setting changes what the program does.

use std::env;
use std::path::{Path, PathBuf};
use std::process::Command;

fn main() {
    let order = Path::new(&env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"))
        .join("robot-node")
        .join("code-order.txt");
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed={}", order.display());
    println!("cargo:rerun-if-env-changed=COVERAGE_CODE_ORDER");
    match applies() {
        Err(Skip::Quietly) => {}
        Err(Skip::Because(why)) => {
            println!("cargo:warning=robot-node links without its code order: {why}")
        }
        Ok(relr) => {
            let bin = "cargo:rustc-link-arg-bin=robot-node";
            match order_files(&order) {
                Ok((script, symbols)) => {
                    println!("{bin}=-Wl,-T,{}", script.display());
                    println!("{bin}=-Wl,--symbol-ordering-file={}", symbols.display());
                    // A name another checkout spells otherwise is skipped, silently.
                    println!("{bin}=-Wl,--no-warn-symbol-ordering");
                }
                Err(why) => {
                    println!("cargo:warning=robot-node links without its code order: {why}")
                }
            }
            if relr {
                println!("{bin}=-Wl,-z,pack-relative-relocs");
            }
        }
    }
}

/// Why the link settings do not apply.
enum Skip {
    /// A debug build, or the user said so: nothing to report.
    Quietly,
    /// A release build where they cannot apply: said as a build warning.
    Because(String),
}

/// Whether the link settings apply, and with them DT_RELR; or why not.
fn applies() -> Result<bool, Skip> {
    let var = |k: &str| env::var(k).unwrap_or_default();
    if var("COVERAGE_CODE_ORDER") == "0" || var("PROFILE") != "release" {
        return Err(Skip::Quietly);
    }
    let because = |why: String| Err(Skip::Because(why));
    if var("TARGET") != "x86_64-unknown-linux-gnu" || var("TARGET") != var("HOST") {
        return because(format!("target {} on host {}", var("TARGET"), var("HOST")));
    }
    if !var("RUSTC_LINKER").is_empty() || var("CARGO_ENCODED_RUSTFLAGS").contains("link") {
        return because("a linker or link flags set by the user".into());
    }
    let rustc = env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    let Some(minor) = run(&rustc, &["--version"]).and_then(|v| version_minor(&v, "rustc 1."))
    else {
        return because(format!("cannot read the version of {rustc}"));
    };
    if minor < 90 {
        return because(format!(
            "rustc 1.{minor} links with the system's linker, not lld"
        ));
    }
    // DT_RELR needs a dynamic loader that applies it: glibc 2.36 or newer.
    let glibc = run("getconf", &["GNU_LIBC_VERSION"])
        .and_then(|v| version_minor(&v, "glibc 2."))
        .unwrap_or(0);
    Ok(glibc >= 36)
}

/// Writes, into `OUT_DIR`, a linker script that gathers the functions of
/// `order` into `.text.hot` before `.text`, each by its name without LLVM's
/// `.llvm.N` suffix (a hash of the module, file paths included, so it
/// differs from one checkout to another), and lld's symbol ordering file of
/// their full names, which orders them hottest first where the names still
/// match. A line that is not a symbol name's characters is refused, so that
/// nothing in the file can be read as a linker command.
fn order_files(order: &Path) -> Result<(PathBuf, PathBuf), String> {
    let text = std::fs::read_to_string(order)
        .map_err(|e| format!("cannot read {}: {e}", order.display()))?;
    let mut script = String::from("SECTIONS\n{\n  .text.hot : {\n");
    let mut symbols = String::new();
    for (n, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let plain = |c: char| c.is_ascii_alphanumeric() || matches!(c, '_' | '.' | '$');
        if !line.chars().all(plain) {
            return Err(format!(
                "{}:{}: not a symbol name: {line:?}",
                order.display(),
                n + 1
            ));
        }
        let name = match line.rfind(".llvm.") {
            Some(i) if line[i + 6..].chars().all(|c| c.is_ascii_digit()) => &line[..i],
            _ => line,
        };
        // `#[cold]` functions (growing a Vec, a contended lock) are in
        // `.text.unlikely.*` sections, whether or not they run.
        script.push_str(&format!("    *(.text.{name}* .text.unlikely.{name}*)\n"));
        symbols.push_str(line);
        symbols.push('\n');
    }
    script.push_str("  }\n}\nINSERT BEFORE .text;\n");
    let dir = PathBuf::from(env::var("OUT_DIR").map_err(|_| "cargo sets no OUT_DIR")?);
    let (ld, sym) = (dir.join("code-order.ld"), dir.join("code-order.sym"));
    for (path, body) in [(&ld, &script), (&sym, &symbols)] {
        std::fs::write(path, body).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    }
    Ok((ld, sym))
}

fn run(cmd: &str, args: &[&str]) -> Option<String> {
    let out = Command::new(cmd).args(args).output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).into_owned())
}

/// `N` of a version printed as `{prefix}N...`.
fn version_minor(text: &str, prefix: &str) -> Option<u32> {
    let rest = text.trim().strip_prefix(prefix)?;
    rest.split(|c: char| !c.is_ascii_digit())
        .next()?
        .parse()
        .ok()
}
