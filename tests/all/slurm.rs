//! On a real one-node Slurm cluster (`tests/slurm/cluster.sh`): docs/scaling.md's submit script,
//! as written there, runs an experiment as a 4-task job array of `homie run --shard auto/4` and
//! merges it in a dependent job; the merged directory equals the unsharded run byte for byte.
//!
//! Where Slurm is not installed (or this is not root, which the cluster needs) the test says so
//! and passes, unless `HOMIE_REQUIRE_SLURM` is set, as CI sets it.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

/// The cluster this test started, stopped (by the pids the script recorded) when dropped.
struct Cluster {
    state: PathBuf,
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = Command::new("bash")
            .arg(homie_tests::root().join("tests/slurm/cluster.sh"))
            .arg("stop")
            .env("HOMIE_SLURM_STATE", &self.state)
            .status();
    }
}

fn installed(program: &str) -> bool {
    Command::new("sh")
        .args(["-c", &format!("command -v {program}")])
        .output()
        .is_ok_and(|o| o.status.success())
}

fn is_root() -> bool {
    Command::new("id")
        .arg("-u")
        .output()
        .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
}

/// A running cluster: one already up is used as it is; otherwise one is started (and stopped
/// with the returned guard). `None` when Slurm cannot run here.
fn cluster(state: &Path) -> Option<Option<Cluster>> {
    if ["sbatch", "slurmctld", "slurmd", "munged"]
        .iter()
        .any(|p| !installed(p))
        || !is_root()
    {
        return None;
    }
    let up = Command::new("sinfo").args(["-h", "-o", "%T"]).output();
    if up.is_ok_and(|o| String::from_utf8_lossy(&o.stdout).contains("idle")) {
        return Some(None);
    }
    let guard = Cluster {
        state: state.to_path_buf(),
    };
    let started = Command::new("bash")
        .arg(homie_tests::root().join("tests/slurm/cluster.sh"))
        .arg("start")
        .env("HOMIE_SLURM_STATE", state)
        .status()
        .expect("cluster.sh runs");
    assert!(started.success(), "the cluster did not start");
    Some(Some(guard))
}

/// The submit script of docs/scaling.md: the `sh` block after its `tested: slurm-submit` mark.
fn submit_script() -> String {
    let doc = std::fs::read_to_string(homie_tests::root().join("docs/scaling.md")).expect("doc");
    let after = doc
        .split_once("<!-- tested: slurm-submit -->")
        .expect("the doc marks its script")
        .1;
    let block = after.split_once("```sh\n").expect("a sh block").1;
    block
        .split_once("```")
        .expect("the block ends")
        .0
        .to_string()
}

/// Waits until Slurm no longer lists job `id` (pending or running).
fn wait_for(id: &str, limit: Duration) {
    let deadline = Instant::now() + limit;
    loop {
        let queue = Command::new("squeue")
            .args(["-h", "-j", id, "-o", "%T"])
            .output()
            .expect("squeue runs");
        if String::from_utf8_lossy(&queue.stdout).trim().is_empty() {
            return;
        }
        assert!(
            Instant::now() < deadline,
            "job {id} did not finish in {limit:?}"
        );
        std::thread::sleep(Duration::from_millis(200));
    }
}

#[test]
fn a_job_array_of_shards_and_its_merge_equal_the_unsharded_run() {
    let dir = tempfile::tempdir().expect("tempdir");
    let Some(_cluster) = cluster(&dir.path().join("slurm")) else {
        assert!(
            std::env::var_os("HOMIE_REQUIRE_SLURM").is_none(),
            "HOMIE_REQUIRE_SLURM is set but Slurm cannot run here (needs slurm-wlm, munge, root)"
        );
        eprintln!("Slurm is not installed (or this is not root): the Slurm test is skipped");
        return;
    };
    let only = ["t001", "t002", "t003", "t004", "t005", "t006"];
    let experiment =
        homie_tests::experiment_config(dir.path(), "oracle", &only, 2, "").expect("loads");
    let whole = dir.path().join("whole");
    experiment
        .run(&whole, &mut homie::experiment::Silent)
        .expect("the unsharded run");

    let run = dir.path().join("run");
    let script = dir.path().join("submit.sh");
    std::fs::write(&script, submit_script()).expect("writes the script");
    let submitted = Command::new("bash")
        .arg(&script)
        .env("HOMIE", env!("CARGO_BIN_EXE_homie"))
        .env("CONFIG", dir.path().join("config.toml"))
        .env("RUN", &run)
        .env("SHARDS", "4")
        .env("CPUS", "1")
        .output()
        .expect("the script runs");
    assert!(submitted.status.success(), "{submitted:?}");
    let merge_job = String::from_utf8_lossy(&submitted.stdout)
        .trim()
        .to_string();
    assert!(!merge_job.is_empty(), "no merge job id: {submitted:?}");
    wait_for(&merge_job, Duration::from_secs(600));

    let log = std::fs::read_to_string(dir.path().join("run.logs/merge.log")).unwrap_or_default();
    assert!(log.contains("merged 12 trials from 4 shards"), "{log}");
    for k in 1..=4 {
        assert!(run.join(format!("shards/{k}-of-4/manifest.json")).is_file());
    }
    homie_tests::assert_same_run_files(&run, &whole);
}
