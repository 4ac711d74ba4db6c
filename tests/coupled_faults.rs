//! Faults of coupled runs (issue 11): a partner that never starts, a frozen side (SIGSTOP), a
//! killed side (kill -9, also one of two OpenFOAM ranks), SIGINT to mpirun, launch and input
//! mistakes. Each run sits under `timeout`; the job must end within 5 s of the fault (or of the
//! link timeout, set short by FOAMDEM_LINK_TIMEOUT, for a frozen side) with a message saying
//! which side failed, post/dem_monitor.csv complete up to the fault and the last restart file
//! loadable. Processes are found as children of our own mpirun and signalled by pid only.
//! Coupled restarts: a run resumed from a DEM restart and OpenFOAM's time folder of the same
//! time ends as the uninterrupted run.

mod ofside;
use foamdem::case::Config;
use foamdem::dem::sim::Simulation;
use ofside::*;
use std::path::Path;
use std::time::Duration;

/// The settling case (one sphere, 10 cells) shortened to `end` s, a restart and an OpenFOAM
/// write every `write` s; meshed, and decomposed for `n` > 1 ranks.
fn small_case(tag: &str, end: f64, write: f64, n: usize) -> Case {
    let case = copy_case("settling", tag);
    let cd = case.join("system/controlDict");
    set_entry(&cd, "endTime", &format!("{end}"));
    set_entry(
        &cd,
        "writeInterval",
        &format!("{}", (write / 1e-4).round() as u64),
    );
    let json = case.join("DEM/dem.json");
    let text = std::fs::read_to_string(&json).unwrap().replace(
        "\"end_time\": 0.15,",
        &format!("\"end_time\": {end}, \"restart\": {{ \"interval\": {write} }},"),
    );
    std::fs::write(&json, text).unwrap();
    sh_ok(&case, "blockMesh > log.blockMesh 2>&1");
    if n > 1 {
        sh_ok(&case, "decomposePar -force > log.decomposePar 2>&1");
    }
    case
}

/// The mpirun line (under timeout) of a coupled run of `n` OpenFOAM ranks, output to log.coupled.
fn launch(n: usize, env: &str) -> String {
    let par = if n > 1 { "-parallel" } else { "" };
    format!(
        "{env} timeout -k 5 120 mpirun --oversubscribe -np {n} demPimpleFoam {par} : -np 1 \
         \"$FOAMDEM\" run . > log.coupled 2>&1 &\nmp=$!\n"
    )
}

/// Shell: waits until the monitor has `lines` data lines, then sets $mpr (mpirun), $dem, $of
/// (the first OpenFOAM rank) and $of2 (the second, if any) to pids found below our timeout $mp.
fn find_pids(lines: usize) -> String {
    format!(
        "for i in $(seq 300); do [ $(cat post/dem_monitor.csv 2>/dev/null | wc -l) -gt {lines} ] && break; sleep 0.1; done\n\
         dem=''; of=''; of2=''; mpr=''\n\
         for c in $(cat /proc/$mp/task/*/children 2>/dev/null); do\n\
           [ \"$(cat /proc/$c/comm 2>/dev/null)\" = mpirun ] && mpr=$c\n\
           for g in $c $(cat /proc/$c/task/*/children 2>/dev/null); do\n\
             case \"$(cat /proc/$g/comm 2>/dev/null)\" in\n\
               foamdem) dem=$g ;;\n\
               demPimpleFoam) if [ -z \"$of\" ]; then of=$g; else of2=$g; fi ;;\n\
             esac; done; done\n\
         [ -n \"$dem\" ] && [ -n \"$of\" ] || {{ echo \"pids not found (dem '$dem', of '$of')\"; kill $mp; exit 99; }}\n\
         echo \"pids: timeout $mp mpirun $mpr dem $dem of $of $of2\"\n"
    )
}

/// Shell: after the fault, waits for mpirun, prints the seconds it took, and checks that none of
/// the job's processes is left.
const AWAIT: &str = "wait $mp; rc=$?; t1=$(date +%s.%N)\n\
    echo \"job ended $(echo \"$t1 - $t0\" | bc) s after the fault, rc $rc\"\n\
    for p in $dem $of $of2; do for i in $(seq 20); do st=$(awk '{print $3}' /proc/$p/stat 2>/dev/null); \
      [ -z \"$st\" ] || [ \"$st\" = Z ] && break; sleep 0.1; done; \
      [ -n \"$st\" ] && [ \"$st\" != Z ] && echo \"orphan $p: $(cat /proc/$p/comm) state $st\"; done\n\
    cat log.coupled\nexit $rc\n";

/// Seconds from the fault to the end of the job, from the script's output.
fn seconds_to_end(log: &str) -> f64 {
    let l = log
        .lines()
        .find(|l| l.starts_with("job ended "))
        .unwrap_or_else(|| panic!("no end line:\n{log}"));
    l["job ended ".len()..]
        .split_whitespace()
        .next()
        .unwrap()
        .parse()
        .unwrap()
}

/// The monitor's data lines are complete (every field a number) with rising times; returns
/// the number of lines and the last time.
fn monitor_intact(case: &Path) -> (usize, f64) {
    let text = std::fs::read_to_string(case.join("post/dem_monitor.csv")).expect("monitor");
    assert!(text.ends_with('\n'), "monitor ends mid-line");
    let mut lines = text.lines();
    let header = lines.next().expect("header");
    let cols = header.split(',').count();
    let mut last = -1.0;
    let mut n = 0;
    for l in lines {
        let f: Vec<f64> = l.split(',').map(|x| x.parse().expect(l)).collect();
        assert_eq!(f.len(), cols, "{l}");
        assert!(f[0] > last, "times not rising at {l}");
        last = f[0];
        n += 1;
    }
    (n, last)
}

/// The monitor is intact and the newest restart loads and is not ahead of it. The driver
/// writes an exchange's restart before that exchange's monitor line (receive, restart,
/// locate .. send, output), so a fault between the two leaves the restart one coupling
/// interval (the settling case's 1e-4 s) past the last monitor line; never more.
fn assert_restart_not_ahead(case: &Path) {
    let (_, t_last) = monitor_intact(case);
    let t_restart = last_restart_loads(case);
    assert!(
        t_restart > 0.0 && t_restart <= t_last + 1e-4 + 1e-9,
        "restart at {t_restart} s, last monitor line at {t_last} s"
    );
}

/// The newest restart file loads into the case's simulation; returns its time.
fn last_restart_loads(case: &Path) -> f64 {
    newest_restart(case).1
}

/// The newest restart file of the case, loaded into its simulation: its path and time.
fn newest_restart(case: &Path) -> (std::path::PathBuf, f64) {
    let mut files: Vec<_> = std::fs::read_dir(case.join("restart"))
        .expect("restart folder")
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "bin"))
        .collect();
    files.sort();
    let last = files.last().expect("a restart file");
    let cfg = Config::load(&case.join("DEM/dem.json")).unwrap();
    let mut sim = Simulation::from_config_unstarted(&cfg).unwrap();
    foamdem::io::restart::read(&mut sim, last).unwrap_or_else(|e| panic!("{e:#}"));
    (last.clone(), sim.time)
}

fn assert_ended_fast(r: &Run, within: f64, needles: &[&str]) -> f64 {
    assert_ne!(r.code, Some(99), "{}", r.log);
    assert!(!r.ok, "the job should fail:\n{}", r.log);
    assert_ne!(r.code, Some(124), "the job hung until timeout:\n{}", r.log);
    assert!(!r.log.contains("orphan "), "processes left:\n{}", r.log);
    let s = seconds_to_end(&r.log);
    assert!(
        s < within,
        "the job ended {s} s after the fault (limit {within} s):\n{}",
        r.log
    );
    for n in needles {
        assert!(r.log.contains(n), "no `{n}` in:\n{}", r.log);
    }
    s
}

#[test]
fn partner_that_never_starts_mpi_ends_the_job() {
    let _g = setup();
    let case = small_case("nostart", 0.02, 0.01, 1);
    // `sleep` never calls MPI_Init: the DEM's MPI_Init waits for it; the watchdog ends it
    let r = sh(
        &case,
        "t0=$(date +%s.%N); FOAMDEM_LINK_TIMEOUT=3 timeout -k 5 60 mpirun --oversubscribe -np 1 \
         sleep 100 : -np 1 \"$FOAMDEM\" run . > log.coupled 2>&1; rc=$?; t1=$(date +%s.%N); \
         echo \"job ended $(echo \"$t1 - $t0\" | bc) s after the fault, rc $rc\"; cat log.coupled; exit $rc",
    );
    let s = assert_ended_fast(
        &r,
        3.0 + 5.0,
        &["DEM side", "never started MPI", "FOAMDEM_LINK_TIMEOUT"],
    );
    println!("figure: coupled_faults/partner_never_starts_seconds = {s:.2} s; reference 3 s (FOAMDEM_LINK_TIMEOUT); tolerance +5 s; pass");
}

/// The MPI_Init watchdogs of both sides take the case's own start limit
/// (constant/couplingProperties `linkStartTimeout`), not only FOAMDEM_LINK_TIMEOUT: a partner
/// that never starts MPI ends the job within 5 s of that limit, not before it. The OpenFOAM
/// side's shim used to read only the variable and held the job for its default 300 s.
fn never_starts(side: &str, tag: &str) -> (Run, f64) {
    let case = small_case(tag, 0.02, 0.01, 1);
    let cp = case.join("constant/couplingProperties");
    let text = std::fs::read_to_string(&cp).unwrap();
    std::fs::write(&cp, format!("{text}\nlinkStartTimeout 3; // s\n")).unwrap();
    let apps = if side == "dem" {
        "-np 1 sleep 100 : -np 1 \"$FOAMDEM\" run ."
    } else {
        "-np 1 demPimpleFoam : -np 1 sleep 100"
    };
    let r = sh(
        &case,
        &format!(
            "unset FOAMDEM_LINK_TIMEOUT; t0=$(date +%s.%N); timeout -k 5 60 mpirun --oversubscribe \
             {apps} > log.coupled 2>&1; rc=$?; t1=$(date +%s.%N); \
             echo \"job ended $(echo \"$t1 - $t0\" | bc) s after the fault, rc $rc\"; cat log.coupled; exit $rc"
        ),
    );
    let s = seconds_to_end(&r.log);
    (r, s)
}

#[test]
fn dem_gives_up_on_a_partner_that_never_starts_by_the_case_limit() {
    let _g = setup();
    let (r, s) = never_starts("dem", "nostart-case");
    assert_ended_fast(
        &r,
        3.0 + 5.0,
        &[
            "DEM side",
            "never started MPI",
            "couplingProperties linkStartTimeout",
        ],
    );
    assert!(s > 3.0, "ended {s} s after the start, before the 3 s limit");
    println!("figure: coupled_faults/dem_partner_never_starts_case_limit_seconds = {s:.2} s; reference 3 s (couplingProperties linkStartTimeout); tolerance +5 s; pass");
}

#[test]
fn openfoam_gives_up_on_a_partner_that_never_starts_by_the_case_limit() {
    let _g = setup();
    let (r, s) = never_starts("of", "nostart-of");
    assert_ended_fast(
        &r,
        3.0 + 5.0,
        &[
            "MPMD shim (OpenFOAM side",
            "never started MPI",
            "constant/couplingProperties linkStartTimeout",
            "limit 3.0 s",
        ],
    );
    assert!(s > 3.0, "ended {s} s after the start, before the 3 s limit");
    println!("figure: coupled_faults/openfoam_partner_never_starts_case_limit_seconds = {s:.2} s; reference 3 s (couplingProperties linkStartTimeout); tolerance +5 s; pass");
}

/// A case the DEM cannot build, found after the world handshake (a periodic axis shorter than
/// three neighbour cut-offs): the DEM's error ends the job at once. It used to hang: the
/// joined communicators' drop disconnected, a collective OpenFOAM never entered.
#[test]
fn case_the_dem_cannot_build_ends_the_job_at_once() {
    let _g = setup();
    let case = small_case("unbuildable", 0.02, 0.01, 1);
    let json = case.join("DEM/dem.json");
    let text = std::fs::read_to_string(&json)
        .unwrap()
        .replace(
            "\"max\": [0.004, 0.004, 0.04] }",
            "\"max\": [0.004, 0.004, 0.04], \"periodic\": [true, false, false] }",
        )
        .replace("\"radius\": 5e-5", "\"radius\": 1e-3")
        .replace(
            "\"min\": [0.0019, 0.0019, 0.0349], \"max\": [0.0021, 0.0021, 0.0351]",
            "\"min\": [0.0005, 0.0005, 0.030], \"max\": [0.0035, 0.0035, 0.034]",
        );
    assert!(text.contains("periodic") && text.contains("1e-3"), "{text}");
    std::fs::write(&json, text).unwrap();
    let r = sh(
        &case,
        "t0=$(date +%s.%N); timeout -k 5 60 mpirun --oversubscribe -np 1 demPimpleFoam : -np 1 \
         \"$FOAMDEM\" run . > log.coupled 2>&1; rc=$?; t1=$(date +%s.%N); \
         echo \"job ended $(echo \"$t1 - $t0\" | bc) s after the fault, rc $rc\"; cat log.coupled; exit $rc",
    );
    // the DEM's own error line, not mpirun's MPI_ABORT notice: Open MPI 4.1 sometimes loses
    // that help text ("Data unpack would read past end of buffer in show_help.c") while the
    // job still ends at once with the DEM's error and a non-zero code
    let s = assert_ended_fast(
        &r,
        5.0,
        &["periodic domain", "neighbour cut-offs", "foamdem: error:"],
    );
    println!("figure: coupled_faults/unbuildable_case_seconds = {s:.2} s; reference 5 s (issue 11: the job ends within 5 s of the fault); tolerance 0; pass");
}

#[test]
fn frozen_dem_makes_openfoam_give_up() {
    let _g = setup();
    let case = small_case("stopdem", 5.0, 0.002, 1);
    let script = format!(
        "{}{}kill -STOP $dem; t0=$(date +%s.%N)\n{}",
        launch(1, "FOAMDEM_LINK_TIMEOUT=3"),
        find_pids(60),
        AWAIT
    );
    let r = sh(&case, &script);
    let s = assert_ended_fast(
        &r,
        3.0 + 5.0,
        &[
            "no answer from the DEM side (foamdem)",
            "FOAMDEM_LINK_TIMEOUT",
        ],
    );
    assert!(s > 2.5, "ended before the timeout: {s} s");
    assert_restart_not_ahead(&case);
    println!("figure: coupled_faults/frozen_dem_seconds = {s:.2} s; reference 3 s (FOAMDEM_LINK_TIMEOUT); tolerance +5 s; pass");
}

#[test]
fn frozen_openfoam_makes_the_dem_give_up() {
    let _g = setup();
    let case = small_case("stopof", 5.0, 0.002, 1);
    let script = format!(
        "{}{}kill -STOP $of; t0=$(date +%s.%N)\n{}",
        launch(1, "FOAMDEM_LINK_TIMEOUT=3"),
        find_pids(60),
        AWAIT
    );
    let r = sh(&case, &script);
    let s = assert_ended_fast(
        &r,
        3.0 + 5.0,
        &["no answer from the OpenFOAM side", "DEM side, pid"],
    );
    assert!(s > 2.5, "ended before the timeout: {s} s");
    assert_restart_not_ahead(&case);
    println!("figure: coupled_faults/frozen_openfoam_seconds = {s:.2} s; reference 3 s (FOAMDEM_LINK_TIMEOUT); tolerance +5 s; pass");
}

/// kill -9 of `who` ("dem", "of" or "of2") in a run of `n` OpenFOAM ranks, after a restart
/// was written.
fn killed(who: &str, n: usize) {
    let _g = setup();
    let case = small_case(&format!("kill-{who}"), 5.0, 0.002, n);
    let script = format!(
        "{}{}kill -9 ${who}; t0=$(date +%s.%N)\n{}",
        launch(n, ""),
        find_pids(60),
        AWAIT
    );
    let r = sh(&case, &script);
    let s = assert_ended_fast(
        &r,
        5.0,
        &[
            "exited on signal 9",
            "the DEM side is MPI world rank",
            "OpenFOAM rank 0 is MPI world rank",
        ],
    );
    let (lines, _) = monitor_intact(&case);
    assert!(lines >= 60, "{lines} monitor lines");
    assert_restart_not_ahead(&case);
    println!("figure: coupled_faults/kill9_{who}_{n}_seconds = {s:.2} s; reference 5 s (issue 11: the job ends within 5 s of the fault); tolerance 0; pass");
}

#[test]
fn dem_killed_ends_the_job_keeping_monitor_and_restart() {
    killed("dem", 1);
}

#[test]
fn openfoam_killed_ends_the_job_keeping_monitor_and_restart() {
    killed("of", 1);
}

#[test]
fn one_of_two_openfoam_ranks_killed_ends_the_job() {
    killed("of2", 2);
}

#[test]
fn sigint_to_mpirun_stops_both_sides_at_one_time() {
    let _g = setup();
    let case = small_case("sigint", 5.0, 1.0, 2);
    let script = format!(
        "{}{}kill -INT $mpr; t0=$(date +%s.%N)\n{}",
        launch(2, ""),
        find_pids(30),
        AWAIT
    );
    let r = sh(&case, &script);
    let s = assert_ended_fast(
        &r,
        5.0,
        &["coupled: stopped by SIGTERM", "finished coupled run"],
    );
    // the stop's restart and OpenFOAM's fields are of one time
    let t = last_restart_loads(&case);
    let folder = case
        .join("processor0")
        .join(format!("{}", (t * 1e6).round() / 1e6));
    assert!(
        folder.join("U").is_file(),
        "no OpenFOAM fields at t = {t}: {}\n{}",
        folder.display(),
        r.log
    );
    let (_, t_last) = monitor_intact(&case);
    assert!(
        t_last < t + 1e-9,
        "monitor at {t_last} past the stop at {t}"
    );
    println!("figure: coupled_faults/sigint_mpirun_seconds = {s:.2} s; reference 5 s (issue 11: the job ends within 5 s of the fault); tolerance 0; pass");
}

/// SIGTERM or SIGINT sent to one process of the job (not to mpirun): that side stops at the
/// next exchange and tells the other, both write the same time (the DEM its restart, OpenFOAM
/// its fields), both say so, the job exits non-zero within 5 s, monitor and restart intact.
fn signal_to_one_side(sig: &str, who: &str, needle: &str) -> f64 {
    let _g = setup();
    let case = small_case(&format!("sig{sig}-{who}"), 5.0, 1.0, 1);
    let script = format!(
        "{}{}kill -{sig} ${who}; t0=$(date +%s.%N)\n{}",
        launch(1, ""),
        find_pids(30),
        AWAIT
    );
    let r = sh(&case, &script);
    let s = assert_ended_fast(&r, 5.0, &[needle, "finished coupled run"]);
    let t = last_restart_loads(&case);
    let folder = case.join(format!("{}", (t * 1e6).round() / 1e6));
    assert!(
        folder.join("U").is_file(),
        "no OpenFOAM fields at the restart's t = {t}: {}\n{}",
        folder.display(),
        r.log
    );
    let (_, t_last) = monitor_intact(&case);
    assert!(
        t_last < t + 1e-9,
        "monitor at {t_last} past the stop at {t}"
    );
    s
}

#[test]
fn sigterm_to_the_dem_stops_both_sides_at_one_time() {
    let s = signal_to_one_side("TERM", "dem", "coupled: stopped by SIGTERM to the DEM");
    println!("figure: coupled_faults/sigterm_dem_seconds = {s:.2} s; reference 5 s (issue 11: the job ends within 5 s of the fault); tolerance 0; pass");
}

#[test]
fn sigint_to_openfoam_stops_both_sides_at_one_time() {
    let s = signal_to_one_side("INT", "of", "coupled: stopped by SIGINT on OpenFOAM rank 0");
    println!("figure: coupled_faults/sigint_openfoam_seconds = {s:.2} s; reference 5 s (issue 11: the job ends within 5 s of the fault); tolerance 0; pass");
}

/// The settling case with 1000 spheres at dt 1.25e-9 s: 80,000 DEM steps per exchange, about
/// 2 s of wall time per interval on a quiet core of this machine (0.97 s was measured at 40,000
/// steps once the DEM got faster: too close to the grace), longer than mpirun's default 1 s
/// grace between the SIGTERM it forwards and its SIGKILL.
fn slow_case(tag: &str) -> Case {
    // (0.5 s: 4e8 steps, under the 1e9-step limit of `dt`)
    let case = small_case(tag, 0.5, 0.25, 1);
    many_spheres(&case);
    let json = case.join("DEM/dem.json");
    let text = std::fs::read_to_string(&json).unwrap();
    assert!(text.contains("\"dt\": 1e-5,"), "{text}");
    std::fs::write(&json, text.replace("\"dt\": 1e-5,", "\"dt\": 1.25e-9,")).unwrap();
    case
}

/// Shell: waits up to 180 s until log.coupled has `needle` (then $pids as [`find_pids`]).
fn await_log(needle: &str) -> String {
    format!(
        "for i in $(seq 1800); do grep -q '{needle}' log.coupled 2>/dev/null && break; sleep 0.1; done\n{}",
        find_pids(0)
    )
}

/// Shell: waits up to 180 s until the monitor has `n` data lines (then $pids as [`find_pids`]).
fn await_lines(n: usize) -> String {
    format!(
        "for i in $(seq 1800); do [ $(cat post/dem_monitor.csv 2>/dev/null | wc -l) -gt {n} ] && break; sleep 0.1; done\n{}",
        find_pids(0)
    )
}

/// The wall time of an interval the DEM reported at the signal ("an interval took X s").
fn reported_interval(log: &str) -> f64 {
    let i = log
        .find("an interval took ")
        .expect("no interval in the signal message")
        + 17;
    log[i..].split_whitespace().next().unwrap().parse().unwrap()
}

/// SIGINT to mpirun when an interval outlasts mpirun's grace: with the grace raised
/// (`odls_base_sigkill_timeout`, as the DEM's note advises) the stop is clean; with the default
/// the kill cuts the interval, and the DEM has said so, before (the one-time note naming both
/// remedies) and at the signal. Before, that run ended with no word from the DEM.
/// mpirun (Open MPI 4.1) sends SIGCONT, waits the grace, sends SIGTERM, waits the grace again
/// and sends SIGKILL, whether or not the job has ended: the job takes twice the grace.
#[test]
fn sigint_to_mpirun_with_an_interval_longer_than_its_grace() {
    let _g = setup();
    let case = slow_case("slowgrace");
    let script = format!(
        "{}{}kill -INT $mpr; t0=$(date +%s.%N)\n{}",
        launch(1, "OMPI_MCA_odls_base_sigkill_timeout=10"),
        await_lines(4),
        AWAIT
    );
    let r = sh(&case, &script);
    let w = reported_interval(&r.log);
    assert!(
        w < 10.0,
        "an interval of {w} s, not shorter than the raised grace:\n{}",
        r.log
    );
    // mpirun: SIGCONT, the grace, SIGTERM, the grace, SIGKILL, whether or not the job ended
    let within = 2.0 * 10.0 + 5.0;
    let s = assert_ended_fast(
        &r,
        within,
        &[
            "coupled: got SIGTERM",
            "coupled: stopped by SIGTERM",
            "finished coupled run",
        ],
    );
    let t = last_restart_loads(&case);
    assert!(
        case.join(format!("{}", (t * 1e6).round() / 1e6))
            .join("U")
            .is_file(),
        "no OpenFOAM fields at the restart's t = {t}:\n{}",
        r.log
    );
    let (_, t_last) = monitor_intact(&case);
    assert!(
        t_last < t + 1e-9,
        "monitor at {t_last} past the stop at {t}"
    );
    println!("figure: coupled_faults/sigint_mpirun_grace10_seconds = {s:.2} s (intervals of {w:.2} s, clean stop, restart at OpenFOAM's time); reference 20 s (twice mpirun's raised grace of 10 s); tolerance +5 s; pass");

    let case = slow_case("slowkill");
    let script = format!(
        "{}{}kill -INT $mpr; t0=$(date +%s.%N)\n{}",
        launch(1, ""),
        await_log("coupled: note: an exchange interval"),
        AWAIT
    );
    let r = sh(&case, &script);
    let s = assert_ended_fast(
        &r,
        5.0,
        &[
            "coupled: note: an exchange interval takes",
            "kill -INT",
            "--mca odls_base_sigkill_timeout",
            "coupled: got SIGTERM",
            "it kills the job 1 s after forwarding",
        ],
    );
    monitor_intact(&case);
    println!("figure: coupled_faults/sigint_mpirun_default_grace_slow_interval_seconds = {s:.2} s; reference 5 s (issue 11: the job ends within 5 s of the fault); tolerance 0; pass");
}

#[test]
fn two_ranks_without_parallel_suggest_it() {
    let _g = setup();
    let case = small_case("noparallel", 0.02, 0.01, 2);
    let r = sh(
        &case,
        "timeout -k 5 60 mpirun --oversubscribe -np 2 demPimpleFoam : -np 1 \"$FOAMDEM\" run . 2>&1",
    );
    assert!(!r.ok && r.code != Some(124), "{}", r.log);
    assert!(r.log.contains("without -parallel"), "{}", r.log);
    assert!(r.elapsed < Duration::from_secs(20), "{:?}", r.elapsed);
}

#[test]
fn end_time_mismatch_is_refused_naming_both_files() {
    let _g = setup();
    let case = small_case("endtime", 0.02, 0.01, 1);
    set_entry(&case.join("system/controlDict"), "endTime", "0.03");
    let r = sh(
        &case,
        "timeout -k 5 60 mpirun --oversubscribe -np 1 demPimpleFoam : -np 1 \"$FOAMDEM\" run . 2>&1",
    );
    assert!(!r.ok && r.code != Some(124), "{}", r.log);
    let c = sh(&case, "\"$FOAMDEM\" check . 2>&1");
    assert!(!c.ok, "check passed:\n{}", c.log);
    for n in [
        "end time mismatch",
        "system/controlDict",
        "DEM/dem.json",
        "set end_time to 0.03 s",
    ] {
        assert!(r.log.contains(n), "run: no `{n}`:\n{}", r.log);
        assert!(c.log.contains(n), "check: no `{n}`:\n{}", c.log);
    }
}

/// The last monitor line's fields and the final U of a run's case.
fn final_state(case: &Path, t_end: &str) -> (Vec<f64>, Vec<f64>) {
    let text = std::fs::read_to_string(case.join("post/dem_monitor.csv")).unwrap();
    let last: Vec<f64> = text
        .lines()
        .last()
        .unwrap()
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    (last, internal_field(&case.join(t_end).join("U"), 10))
}

/// 1000 spheres over 7 of the 10 cells instead of one: at every exchange some cross a cell
/// face, so alpha changes there and the fluid moves (a resume that lost d(alpha)/dt's old time
/// or the flux would show).
fn many_spheres(case: &Path) {
    let json = case.join("DEM/dem.json");
    let text = std::fs::read_to_string(&json)
        .unwrap()
        .replace("\"count\": 1,", "\"count\": 1000,")
        .replace(
            "\"min\": [0.0019, 0.0019, 0.0349], \"max\": [0.0021, 0.0021, 0.0351]",
            "\"min\": [0.0002, 0.0002, 0.008], \"max\": [0.0038, 0.0038, 0.036]",
        );
    assert!(
        text.contains("\"count\": 1000,") && text.contains("0.0038, 0.036"),
        "{text}"
    );
    std::fs::write(&json, text).unwrap();
}

/// A serial coupled run of `case` to its end, under timeout.
fn run_to_end(case: &Path) {
    sh_ok(
        case,
        "timeout -k 5 120 mpirun --oversubscribe -np 1 demPimpleFoam : -np 1 \"$FOAMDEM\" run . \
         > log.coupled 2>&1 || { cat log.coupled; exit 1; }",
    );
}

/// Sets the case to resume from the DEM restart `rst` (relative to the case) and OpenFOAM's
/// latest time folder.
fn resume_from(case: &Path, rst: &str) {
    set_entry(&case.join("system/controlDict"), "startFrom", "latestTime");
    let json = case.join("DEM/dem.json");
    let text = std::fs::read_to_string(&json).unwrap().replace(
        "\"restart\": {",
        &format!("\"restart\": {{ \"from\": \"{rst}\","),
    );
    std::fs::write(&json, text).unwrap();
}

#[test]
fn killed_coupled_run_resumes_to_the_uninterrupted_result() {
    let _g = setup();
    let full = small_case("killres-full", 0.04, 0.005, 1);
    many_spheres(&full);
    run_to_end(&full);
    run_to_end(&full);
    let run = small_case("killres-run", 0.04, 0.005, 1);
    many_spheres(&run);
    // kill -9 of the DEM after t = 0.015 s
    let script = format!(
        "{}{}kill -9 $dem; t0=$(date +%s.%N)\n{}",
        launch(1, ""),
        find_pids(150),
        AWAIT
    );
    let r = sh(&run, &script);
    assert!(!r.ok && r.log.contains("exited on signal 9"), "{}", r.log);
    let (rst, t_r) = newest_restart(&run);
    assert!(t_r >= 0.01 - 1e-9 && t_r < 0.04 - 1e-9, "restart at {t_r}");
    // OpenFOAM may have written a time folder the DEM did not reach: the resume starts from the
    // restart's time (a later latestTime would be refused by the span check)
    for e in std::fs::read_dir(&*run).unwrap() {
        let p = e.unwrap().path();
        let t = p.file_name().unwrap().to_str().unwrap().parse::<f64>();
        if t.is_ok_and(|t| t > t_r + 1e-9) {
            std::fs::remove_dir_all(&p).unwrap();
        }
    }
    let rel = rst
        .strip_prefix(&*run)
        .unwrap()
        .to_str()
        .unwrap()
        .to_string();
    resume_from(&run, &rel);
    run_to_end(&run);
    let full_mon = std::fs::read_to_string(full.join("post/dem_monitor.csv")).unwrap();
    let run_mon = std::fs::read_to_string(run.join("post/dem_monitor.csv")).unwrap();
    let (_, u_full) = final_state(&full, "0.04");
    let (_, u_run) = final_state(&run, "0.04");
    let du = u_full
        .iter()
        .zip(&u_run)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    println!(
        "figure: coupled_faults/kill9_resume_U_max_diff = {du:e} m/s (killed at t > 0.015 s, resumed from t = {t_r} s); reference 0 (uninterrupted run); tolerance 0; {}",
        if du == 0.0 && full_mon == run_mon { "pass" } else { "MISS" }
    );
    assert!(full_mon == run_mon, "monitors differ");
    assert!(u_full == u_run, "U at 0.04 s differs by up to {du:e} m/s");
}

#[test]
fn run_stopped_by_sigint_resumes_to_the_uninterrupted_result() {
    let _g = setup();
    let full = small_case("intres-full", 0.04, 0.005, 1);
    many_spheres(&full);
    run_to_end(&full);
    let run = small_case("intres-run", 0.04, 0.005, 1);
    many_spheres(&run);
    let script = format!(
        "{}{}kill -INT $mpr; t0=$(date +%s.%N)\n{}",
        launch(1, ""),
        find_pids(150),
        AWAIT
    );
    let r = sh(&run, &script);
    assert!(
        !r.ok && r.log.contains("coupled: stopped by SIGTERM"),
        "{}",
        r.log
    );
    // both sides stopped at one time: the stop's restart and OpenFOAM's latest folder
    let (rst, t_s) = newest_restart(&run);
    let latest = std::fs::read_dir(&*run)
        .unwrap()
        .filter_map(|e| e.unwrap().file_name().to_str()?.parse::<f64>().ok())
        .fold(0.0, f64::max);
    assert!(
        (latest - t_s).abs() < 1e-9,
        "OpenFOAM's latest time {latest}, the DEM's restart {t_s}"
    );
    let rel = rst
        .strip_prefix(&*run)
        .unwrap()
        .to_str()
        .unwrap()
        .to_string();
    resume_from(&run, &rel);
    run_to_end(&run);
    let full_mon = std::fs::read_to_string(full.join("post/dem_monitor.csv")).unwrap();
    let run_mon = std::fs::read_to_string(run.join("post/dem_monitor.csv")).unwrap();
    let (_, u_full) = final_state(&full, "0.04");
    let (_, u_run) = final_state(&run, "0.04");
    let du = u_full
        .iter()
        .zip(&u_run)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    println!(
        "figure: coupled_faults/sigint_resume_U_max_diff = {du:e} m/s (stopped at t = {t_s} s); reference 0 (uninterrupted run); tolerance 0; {}",
        if du == 0.0 && full_mon == run_mon { "pass" } else { "MISS" }
    );
    assert!(full_mon == run_mon, "monitors differ");
    assert!(u_full == u_run, "U at 0.04 s differs by up to {du:e} m/s");
}

#[test]
fn resumed_coupled_run_ends_as_the_uninterrupted_one() {
    let _g = setup();
    let full = small_case("resume-full", 0.02, 0.01, 1);
    many_spheres(&full);
    run_to_end(&full);
    sh_ok(
        &full,
        "timeout -k 5 120 mpirun --oversubscribe -np 1 demPimpleFoam : -np 1 \"$FOAMDEM\" run . > log.coupled 2>&1 || { cat log.coupled; exit 1; }",
    );
    // the run as killed after t = 0.01: OpenFOAM's folders up to 0.01, the DEM restart there
    let part = copy_case("settling", "resume-part");
    for sub in ["constant", "system", "DEM", "0", "0.01", "restart"] {
        sh_ok(
            &part,
            &format!("rm -rf {sub} && cp -r '{}/{sub}' {sub}", full.display()),
        );
    }
    let rst = "restart/restart_000000001000.bin";
    assert!(part.join(rst).is_file());
    // its monitor as it was then
    let mon = std::fs::read_to_string(full.join("post/dem_monitor.csv")).unwrap();
    let head: String = mon
        .lines()
        .filter(|l| {
            l.split(',')
                .next()
                .unwrap()
                .parse::<f64>()
                .map_or(true, |t| t < 0.01 + 1e-9)
        })
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::create_dir_all(part.join("post")).unwrap();
    std::fs::write(part.join("post/dem_monitor.csv"), head).unwrap();
    resume_from(&part, rst);
    run_to_end(&part);
    // the progress line's total is the run's (OpenFOAM's endTime, which end_time matches)
    let log = std::fs::read_to_string(full.join("log.coupled")).unwrap();
    assert!(
        log.contains("step 2000/2000 "),
        "no `step 2000/2000`:\n{log}"
    );
    let (m_full, u_full) = final_state(&full, "0.02");
    let (m_part, u_part) = final_state(&part, "0.02");
    let full_mon = std::fs::read_to_string(full.join("post/dem_monitor.csv")).unwrap();
    let part_mon = std::fs::read_to_string(part.join("post/dem_monitor.csv")).unwrap();
    assert_eq!(
        full_mon.lines().count(),
        part_mon.lines().count(),
        "monitor lines"
    );
    let u_max = u_full.iter().map(|u| u.abs()).fold(0.0, f64::max);
    assert!(u_max > 1e-5, "the fluid hardly moves: max |U| {u_max} m/s");
    let dm = m_full
        .iter()
        .zip(&m_part)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let du = u_full
        .iter()
        .zip(&u_part)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    println!(
        "figure: coupled_faults/resume_monitor_max_diff = {dm:e}; reference 0 (uninterrupted run); tolerance 0; {}",
        if dm == 0.0 { "pass" } else { "MISS" }
    );
    println!(
        "figure: coupled_faults/resume_U_max_diff = {du:e} m/s (max |U| {u_max:.3e} m/s); reference 0 (uninterrupted run); tolerance 0; {}",
        if du == 0.0 { "pass" } else { "MISS" }
    );
    // bit for bit; without OpenFOAM reading alpha and alphaPhi back this case differed by
    // 6.3e-7 m/s in U (max |U| 2.6e-3 m/s) and 1.4e-7 in the monitor
    assert!(
        full_mon == part_mon,
        "monitors differ (largest last-line difference {dm:e})"
    );
    assert!(u_full == u_part, "U at 0.02 s differs by up to {du:e} m/s");
}
