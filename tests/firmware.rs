//! The release-timing firmware under QEMU against the host core (MODEL.md 11).
//!
//! Builds `firmware-sim/` for the Cortex-M4F (`mps2-an386`, and `netduinoplus2` with the feature
//! of that name) and the Cortex-M0 (`lm3s6965evb -cpu cortex-m0`), in both real types (f32, the
//! M4F's default, and the core's fixed point `cropdust_core::fixed::Fx`, the M0's default), runs
//! it under QEMU with a timeout (the runner `firmware-sim/qemu.sh`, which decodes the firmware's
//! defmt frames with `defmt-print`, so the tests read decoded lines), and checks that the
//! decision and its cost logged by every tick of the 5 Hz task, and the published one at the end,
//! are bit-identical to what the host core computes in the same type for the same built-in pass
//! (`cropdust_core::timing::Pass::builtin`). A missing QEMU, rustup target, flip-link or
//! defmt-print fails the test with a message saying how to install it (`firmware-sim/run.sh`
//! installs them).
//!
//! The stress build (cargo feature `stress`) runs seeded random and malformed passes
//! through the same decision on each board; the `*_stress_matches_host` tests run the same
//! cases (the same source, `firmware-sim/src/stress_cases.rs`) through the host core in the same
//! real type and require the identical tally: counts per outcome and error variant and the
//! digest of every result's bits.

use std::path::{Path, PathBuf};
use std::process::Command;

use cropdust_core::fixed::{Fx, OnboardFx, onboard_decision_fx};
use cropdust_core::timing::{Onboard, Pass, onboard_decision};

/// The firmware's stress cases and their tally, the same source the `stress` build compiles.
#[path = "../firmware-sim/src/stress_cases.rs"]
mod stress_cases;

fn firmware_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join("firmware-sim")
}

fn require_tools(target: &str) {
    let qemu = Command::new("qemu-system-arm").arg("--version").output();
    assert!(
        matches!(&qemu, Ok(o) if o.status.success()),
        "qemu-system-arm is not installed: run `apt-get install -y qemu-system-arm` \
         (or firmware-sim/run.sh, which installs it)"
    );
    let installed = Command::new("rustup")
        .args(["target", "list", "--installed"])
        .output()
        .expect("rustup is needed to check the Cortex-M targets");
    let list = String::from_utf8_lossy(&installed.stdout);
    assert!(
        list.lines().any(|l| l.trim() == target),
        "rust target {target} is not installed: run `rustup target add {target}` \
         (or firmware-sim/run.sh, which installs it)"
    );
    for tool in ["flip-link", "defmt-print"] {
        let found = Command::new(tool).arg("--version").output().is_ok()
            || std::env::var_os("HOME")
                .map(|h| Path::new(&h).join(".cargo/bin").join(tool).exists())
                .unwrap_or(false);
        assert!(
            found,
            "{tool} is not installed: run `cargo install {tool}` (or firmware-sim/run.sh, which \
             installs it)"
        );
    }
}

/// Builds and runs the firmware for `target` with the cargo feature `feature` (`""` for none)
/// under QEMU (the runner of `firmware-sim/.cargo/config.toml`, itself under `timeout`),
/// returning its output. A build with features gets its own target directory,
/// `target/<features, joined by ->` (the one firmware-sim/run.sh uses), so that it does not
/// evict the default.
fn run_firmware_with(target: &str, feature: &str) -> String {
    require_tools(target);
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let dir = firmware_dir();
    let mut cmd = Command::new("timeout");
    cmd.arg("1200")
        .arg(cargo)
        .args(["run", "--release", "--quiet", "--target", target])
        .current_dir(&dir);
    if !feature.is_empty() {
        cmd.args(["--features", feature]);
        cmd.env(
            "CARGO_TARGET_DIR",
            dir.join("target").join(feature.replace(',', "-")),
        );
    }
    let out = cmd
        // The firmware's link flags come from its own config; a global RUSTFLAGS would replace them.
        .env_remove("RUSTFLAGS")
        .env_remove("CARGO_ENCODED_RUSTFLAGS")
        .env_remove("CARGO_BUILD_TARGET")
        .output()
        .expect("running cargo for the firmware");
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "firmware for {target} failed ({}):\n{stdout}\n{stderr}",
        out.status
    );
    stdout
}

/// The bit pattern printed as `name=<decimal> (0x<hex>)` on the line starting with `prefix`.
fn bits(output: &str, prefix: &str, name: &str) -> u32 {
    let hex = hex_of(output, prefix, name, 8);
    u32::from_str_radix(&hex, 16).unwrap_or_else(|e| panic!("bad hex {hex}: {e}"))
}

/// The raw I32F32 bits (16 hex digits) printed as `name=<decimal> (0x<hex>)` by the `fixed` build.
fn bits64(output: &str, prefix: &str, name: &str) -> i64 {
    let hex = hex_of(output, prefix, name, 16);
    u64::from_str_radix(&hex, 16).unwrap_or_else(|e| panic!("bad hex {hex}: {e}")) as i64
}

/// The `digits` hex digits after `name=<decimal> (0x` on the line starting with `prefix`.
fn hex_of(output: &str, prefix: &str, name: &str, digits: usize) -> String {
    let line = output
        .lines()
        .find(|l| l.starts_with(prefix))
        .unwrap_or_else(|| panic!("no `{prefix}` line in the firmware output:\n{output}"));
    let at = line
        .find(&format!("{name}="))
        .unwrap_or_else(|| panic!("no `{name}=` in `{line}`"));
    let rest = &line[at..];
    let open = rest
        .find("(0x")
        .unwrap_or_else(|| panic!("no bits for {name} in `{line}`"));
    let hex = rest
        .get(open + 3..open + 3 + digits)
        .unwrap_or_else(|| panic!("short bits for {name} in `{line}`"));
    assert!(
        rest[open + 3 + digits..].starts_with(')'),
        "expected {digits} hex digits for {name} in `{line}`"
    );
    hex.to_string()
}

/// Each tick's logged lines (`tick <n>: decision: ...`, `tick <n>: pi: ...`) without their
/// `tick <n>: ` prefix, in tick order: one text per tick, read like the final report.
fn ticks(output: &str) -> Vec<String> {
    let mut per_tick: Vec<String> = Vec::new();
    for line in output.lines() {
        let Some(rest) = line.strip_prefix("tick ") else {
            continue;
        };
        let Some((n, body)) = rest.split_once(": ") else {
            continue;
        };
        let n: usize = n
            .parse()
            .unwrap_or_else(|e| panic!("bad tick number in `{line}`: {e}"));
        assert!(
            n >= 1 && n <= per_tick.len() + 1,
            "tick {n} out of order:\n{output}"
        );
        if n > per_tick.len() {
            per_tick.push(String::new());
        }
        per_tick[n - 1].push_str(body);
        per_tick[n - 1].push('\n');
    }
    assert!(
        !per_tick.is_empty(),
        "no tick lines in the firmware output:\n{output}"
    );
    per_tick
}

/// The final report and every tick's lines of `out`, each with a `decision:` and a `pi:` line.
fn reports(out: &str) -> Vec<String> {
    let mut all = vec![out.to_string()];
    all.extend(ticks(out));
    all
}

/// The f32 build (`feature`: `""` on the M4F, where f32 is the default, `"f32"` on the M0,
/// `"netduinoplus2"` on that board) against the host core in f32: every tick's decision and the
/// published one. Today every tick plans the built-in pass from the same planner state (the
/// firmware's `decision::flight_state`), so each equals the host's one decision.
fn check_against_host(target: &str, feature: &str) {
    let out = run_firmware_with(target, feature);
    assert!(out.contains("real: f32"), "{out}");
    let pass = Pass::<f32>::builtin();
    let mut planner = Box::new(Onboard::EMPTY);
    planner.init(&pass).expect("built-in pass is valid");
    let d = onboard_decision(&mut planner, &pass).expect("host decision");
    let want = (d.t_i.to_bits(), d.t_f.to_bits(), d.pi.to_bits());
    for report in reports(&out) {
        let got = (
            bits(&report, "decision:", "T_i"),
            bits(&report, "decision:", "T_f"),
            bits(&report, "pi:", "pi"),
        );
        assert_eq!(
            got, want,
            "{target}: firmware decision (T_i, T_f, Pi) bits differ from the host's \
             ({} {} {}):\n{out}",
            d.t_i, d.t_f, d.pi
        );
    }
    // The firmware measured itself: the report lines are there and plausible.
    assert!(out.contains("guest instructions per decision: "), "{out}");
    assert!(out.contains("guest instructions per tick: "), "{out}");
    assert!(out.contains("stack high-water: "), "{out}");
}

#[test]
fn m4f_decision_is_bit_identical_to_host() {
    check_against_host("thumbv7em-none-eabihf", "");
}

#[test]
fn netduinoplus2_decision_is_bit_identical_to_host() {
    check_against_host("thumbv7em-none-eabihf", "netduinoplus2");
}

#[test]
fn m0_f32_decision_is_bit_identical_to_host() {
    check_against_host("thumbv6m-none-eabi", "f32");
}

/// The `fixed` build (planner in `cropdust_core::fixed::Fx`) against the host core in the same
/// fixed-point type: bit-identical decision, as for f32.
///
/// `feature`: `"fixed"` on the M4F, `""` on the M0, where fixed point is the default.
fn check_fixed_against_host(target: &str, feature: &str) {
    let out = run_firmware_with(target, feature);
    assert!(out.contains("real: fixed point I32F32"), "{out}");
    let pass = Pass::<Fx>::builtin();
    let mut planner = Box::new(OnboardFx::EMPTY);
    planner.init(&pass).expect("built-in pass is valid");
    let d = onboard_decision_fx(&mut planner, &pass).expect("host decision");
    let want = (d.t_i.to_bits(), d.t_f.to_bits(), d.pi.to_bits());
    for report in reports(&out) {
        let got = (
            bits64(&report, "decision:", "T_i"),
            bits64(&report, "decision:", "T_f"),
            bits64(&report, "pi:", "pi"),
        );
        assert_eq!(
            got, want,
            "{target}: fixed-point firmware decision bits differ from the host's ({:?}):\n{out}",
            d
        );
    }
    assert!(out.contains("guest instructions per decision: "), "{out}");
}

#[test]
fn m0_fixed_decision_is_bit_identical_to_host() {
    check_fixed_against_host("thumbv6m-none-eabi", "");
}

#[test]
fn m4f_fixed_decision_is_bit_identical_to_host() {
    check_fixed_against_host("thumbv7em-none-eabihf", "fixed");
}

#[test]
fn firmware_panic_exits_with_failure() {
    let target = "thumbv7em-none-eabihf";
    require_tools(target);
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let dir = firmware_dir();
    let out = Command::new("timeout")
        .arg("600")
        .arg(cargo)
        .args(["run", "--release", "--quiet", "--target", target])
        .args(["--features", "panic-selftest"])
        .current_dir(&dir)
        // Its own target directory, so that this build does not evict the normal one.
        .env(
            "CARGO_TARGET_DIR",
            dir.join("target").join("panic-selftest"),
        )
        .env_remove("RUSTFLAGS")
        .env_remove("CARGO_ENCODED_RUSTFLAGS")
        .env_remove("CARGO_BUILD_TARGET")
        .output()
        .expect("running cargo for the firmware");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        !out.status.success(),
        "a panicking firmware must exit with failure:\n{stdout}"
    );
    assert!(
        stdout.contains("panic: "),
        "the panic handler prints its reason:\n{stdout}"
    );
}

/// The firmware's stress run (cargo feature `stress`, plus `extra`) on `target`, against the
/// same stress cases run by the host core in the same real type: the `stress:` lines (counts
/// per outcome and error variant, and the digest of every result's bits) must be identical.
fn check_stress<R: cropdust_core::Real>(
    target: &str,
    extra: &str,
    real: &str,
    host: &mut stress_cases::Board<R>,
    decide: stress_cases::Decide<R>,
    bits: fn(R) -> u64,
) {
    let features = if extra.is_empty() {
        "stress".to_string()
    } else {
        format!("stress,{extra}")
    };
    let out = run_firmware_with(target, &features);
    assert!(out.contains(&format!("real: {real}")), "{out}");
    // The firmware's case count (a per-build constant of firmware-sim/src/stress.rs).
    let cases: u32 = out
        .lines()
        .find_map(|l| l.strip_prefix("stress: "))
        .and_then(|l| l.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no `stress: <n> cases` line:\n{out}"));
    assert!(cases >= 200, "{out}");
    let tally = stress_cases::run_all(cases, host, decide, bits);
    assert_eq!(tally.violations, 0, "host: {tally}");
    assert!(
        tally.ok > cases / 4 && tally.error_count() > cases / 4,
        "{tally}"
    );
    for (name, n) in stress_cases::ERROR_NAMES.iter().zip(tally.errors) {
        // InvertedBounds is unreachable through a decision: the pass's bounds are [0, T] with
        // T validated positive first.
        assert!(n > 0 || *name == "InvertedBounds", "no {name} in {tally}");
    }
    let firmware: Vec<&str> = out.lines().filter(|l| l.starts_with("stress: ")).collect();
    let want = tally.to_string();
    let want: Vec<&str> = want.lines().collect();
    assert_eq!(
        firmware, want,
        "{target} ({features}): the firmware's stress tally differs from the host's:\n{out}"
    );
}

fn f32_bits(x: f32) -> u64 {
    u64::from(x.to_bits())
}

fn fx_bits(x: Fx) -> u64 {
    x.to_bits() as u64
}

#[test]
fn m4f_stress_matches_host() {
    let mut host = Box::new(Onboard::EMPTY);
    check_stress(
        "thumbv7em-none-eabihf",
        "",
        "f32",
        &mut host,
        onboard_decision,
        f32_bits,
    );
}

#[test]
fn m0_f32_stress_matches_host() {
    let mut host = Box::new(Onboard::EMPTY);
    check_stress(
        "thumbv6m-none-eabi",
        "f32",
        "f32",
        &mut host,
        onboard_decision,
        f32_bits,
    );
}

#[test]
fn m4f_fixed_stress_matches_host() {
    let mut host = Box::new(OnboardFx::EMPTY);
    check_stress(
        "thumbv7em-none-eabihf",
        "fixed",
        "fixed point",
        &mut host,
        onboard_decision_fx,
        fx_bits,
    );
}

#[test]
fn m0_fixed_stress_matches_host() {
    let mut host = Box::new(OnboardFx::EMPTY);
    check_stress(
        "thumbv6m-none-eabi",
        "",
        "fixed point",
        &mut host,
        onboard_decision_fx,
        fx_bits,
    );
}
