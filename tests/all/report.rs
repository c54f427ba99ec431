//! `homie report` on real runs: what one run's report holds, two runs side by side with their
//! comparison, refusals, and the page at work in a real headless Chromium: the default run's
//! report (under 5 MB, nothing fetched, no page errors, filter, sort and journal viewer at
//! work, a screenshot that is not blank), the failed-only filter, and markup in an answer shown
//! as text.
//!
//! The browser test needs Chromium on `PATH` (Debian's `chromium`); where it is absent it says
//! so and passes, unless `HOMIE_REQUIRE_CHROMIUM` is set, as CI sets it.

use crate::{homie, homie_ok, small_run};
use base64::Engine;
use homie_tests::browser::{Chromium, find_chromium};
use std::io::Read;
use std::path::Path;

/// Tasks the symbolic planner solves (t001, t008) and fails (t005, t011) at seed 7.
const TASKS: [&str; 4] = ["t001", "t005", "t008", "t011"];

/// A planner answer that would run script in the page if it were not escaped.
const HOSTILE: &str = "Analysis: <img src=x onerror=\"window.injected=1\"><script>window.injected=2</script>\n\
Subtask: [Go to, fridge]\nModel: navigate\n---\nAnalysis: </pre></details><b>bold</b>\n\
Subtask: [End]\nModel: navigate\n";

/// A scripted run of t008 whose answers hold HTML ([`HOSTILE`]); returns its directory.
fn hostile_run(dir: &Path) -> std::path::PathBuf {
    std::fs::write(dir.join("hostile.txt"), HOSTILE).expect("script");
    let config = dir.join("hostile.toml");
    let text = format!(
        "[experiment]\nname = \"hostile\"\ntasks = [{:?}]\nonly = [\"t008\"]\ntrials = 1\n\
         output = {:?}\n\n[planner]\nname = \"scripted\"\n[planner.options]\nscript = {:?}\n",
        homie_tests::root()
            .join("scenes/tasks")
            .display()
            .to_string(),
        dir.display().to_string(),
        dir.join("hostile.txt").display().to_string()
    );
    std::fs::write(&config, text).expect("config");
    homie_ok(&["run", &config.display().to_string(), "--quiet"]);
    dir.join("hostile")
}

/// `homie report` of `runs` into `out`; the page.
fn report(runs: &[&Path], out: &Path) -> String {
    let mut args = vec!["report".to_string()];
    args.extend(runs.iter().map(|run| run.display().to_string()));
    args.extend(["--out".to_string(), out.display().to_string()]);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let said = homie_ok(&args);
    assert!(said.contains("written to"), "{said}");
    std::fs::read_to_string(out).expect("report")
}

/// The journal renderings embedded in `html`, inflated.
fn journals(html: &str) -> serde_json::Value {
    let start = html.find("id=\"journals\"").expect("journals script");
    let start = start + html[start..].find('>').expect("tag end") + 1;
    let end = start + html[start..].find("</script>").expect("script end");
    let bytes = base64::engine::general_purpose::STANDARD
        .decode(html[start..end].trim())
        .expect("base64");
    let mut json = String::new();
    flate2::read::GzDecoder::new(bytes.as_slice())
        .read_to_string(&mut json)
        .expect("gzip");
    serde_json::from_str(&json).expect("JSON")
}

/// `text` with the HTML escapes the report's templates write turned back.
fn unescape(text: &str) -> String {
    text.replace("&#x2f;", "/")
        .replace("&#x27;", "'")
        .replace("&quot;", "\"")
        .replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&amp;", "&")
}

/// Every `src` and `href` value of `html`, unescaped.
fn links(html: &str) -> Vec<String> {
    let mut found = Vec::new();
    for attribute in ["src=\"", "href=\""] {
        let mut rest = html;
        while let Some(at) = rest.find(attribute) {
            rest = &rest[at + attribute.len()..];
            let end = rest.find('"').unwrap_or(rest.len());
            found.push(unescape(&rest[..end]));
        }
    }
    found
}

#[test]
fn a_report_holds_the_metrics_every_task_and_journal_and_fetches_nothing() {
    let dir = tempfile::tempdir().expect("tempdir");
    let run = small_run(dir.path(), "symbolic", "symbolic", &TASKS, true);
    let said = homie_ok(&["report", &run.display().to_string()]);
    assert!(said.contains("report of 1 run (4 trials"), "{said}");
    let html = std::fs::read_to_string(run.join("report.html")).expect("report");

    let metrics: serde_json::Value =
        serde_json::from_slice(&std::fs::read(run.join("metrics.json")).expect("metrics"))
            .expect("JSON");
    let sr = &metrics["overall"]["sr"];
    let cell = |key: &str| format!("{:.1}", sr[key].as_f64().expect("number") * 100.0);
    let sr_cell = format!("{} [{}, {}]", cell("value"), cell("low"), cell("high"));
    assert!(html.contains(&format!("<td>{sr_cell}</td>")), "{sr_cell}");
    for task in TASKS {
        assert!(html.contains(&format!("<tr id=\"task-{task}\"")), "{task}");
    }
    assert!(html.contains("<tr id=\"task-t005\" data-failed=\"1\">"));
    assert!(html.contains("<tr id=\"task-t001\" data-failed=\"0\">"));
    assert_eq!(html.matches("<svg ").count(), 5, "five charts");

    // Nothing is fetched: every link is in the page or a picture of the run, relative.
    for link in links(&html) {
        assert!(!link.contains("://"), "{link}");
        if !link.starts_with('#') {
            assert!(run.join(&link).is_file(), "{link}");
        }
    }
    assert!(!html.contains("<link"));
    assert!(links(&html).contains(&"images/t005-1/top-down.png".to_string()));

    let journals = journals(&html);
    let keys: Vec<&String> = journals.as_object().expect("object").keys().collect();
    assert_eq!(keys, ["0/t001-1", "0/t005-1", "0/t008-1", "0/t011-1"]);
    let t005 = journals["0/t005-1"].as_str().expect("html");
    assert!(
        t005.contains("<h3>Round 1: [") && t005.contains("failure"),
        "{t005}"
    );
    assert!(t005.contains("System prompt") && t005.contains("Goal conditions"));

    // From another folder the pictures are linked through it; the same runs, the same bytes.
    let again = report(&[&run], &dir.path().join("again.html"));
    assert!(links(&again).contains(&"symbolic/images/t005-1/top-down.png".to_string()));
    assert_eq!(report(&[&run], &dir.path().join("again.html")), again);
}

#[test]
fn a_report_of_two_runs_shows_both_with_their_comparison() {
    let dir = tempfile::tempdir().expect("tempdir");
    let oracle = small_run(dir.path(), "oracle", "oracle", &TASKS, false);
    let symbolic = small_run(dir.path(), "symbolic", "symbolic", &TASKS, false);
    let html = report(&[&oracle, &symbolic], &dir.path().join("both.html"));
    assert!(html.contains("<h3>A: oracle</h3>") && html.contains("<h3>B: symbolic</h3>"));
    assert!(html.contains("<h3>B against A</h3>"));
    assert!(html.contains(
        "McNemar's exact test of SR: 2 trials solved by A only, 0 by B only, p = 5.000e-1."
    ));
    assert!(html.contains("<tr><th>SR</th><td>100.0</td><td>50.0</td><td>-50.0 ["));
    assert!(html.contains("<a href=\"#task-t005\">t005</a> 1→0/1"));
    assert!(html.contains("<a href=\"#task-t011\">t011</a> 1→0/1"));
    let keys = journals(&html);
    assert!(keys.get("0/t005-1").is_some() && keys.get("1/t005-1").is_some());

    // Runs of other tasks are shown side by side, their comparison refused with the reason.
    let other = small_run(dir.path(), "other", "oracle", &["t001"], false);
    let html = report(&[&oracle, &other], &dir.path().join("other.html"));
    assert!(html.contains("not comparable: "), "the refusal is shown");
    assert!(html.contains("<h3>B: other</h3>"));
}

#[test]
fn text_from_the_journals_is_shown_as_text_never_as_markup() {
    let dir = tempfile::tempdir().expect("tempdir");
    let run = hostile_run(dir.path());
    let html = report(&[&run], &run.join("report.html"));
    let journal = journals(&html)["0/t008-1"]
        .as_str()
        .expect("html")
        .to_string();
    assert!(
        journal.contains("&lt;script&gt;window.injected=2&lt;&#x2f;script&gt;"),
        "{journal}"
    );
    assert!(journal.contains("&lt;&#x2f;pre&gt;&lt;&#x2f;details&gt;&lt;b&gt;bold"));
    assert!(!journal.contains("<script") && !journal.contains("<b>"));
    assert!(!journal.contains("<img src=x"));
}

#[test]
fn report_refuses_a_missing_run_too_many_runs_and_an_output_among_the_journals() {
    let dir = tempfile::tempdir().expect("tempdir");
    let missing = dir.path().join("missing");
    let out = homie(&["report", &missing.display().to_string()]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("missing"), "{stderr}");

    let run = small_run(dir.path(), "one", "oracle", &["t001"], false);
    let journal_dir = run.join("journals").join("report.html");
    let out = homie(&[
        "report",
        &run.display().to_string(),
        "--out",
        &journal_dir.display().to_string(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("journals/ folder"), "{stderr}");
    assert!(!journal_dir.exists());

    let run = run.display().to_string();
    let mut args = vec!["report"];
    args.extend(std::iter::repeat_n(run.as_str(), 27));
    let out = homie(&args);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("1 to 26 run directories, not 27"),
        "{stderr}"
    );
}

/// The share of pixels of the PNG `bytes` that are not white, and how many colours it has.
fn ink(bytes: &[u8]) -> (f64, usize) {
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = decoder.read_info().expect("PNG header");
    let mut pixels = vec![0; reader.output_buffer_size().expect("size")];
    let info = reader.next_frame(&mut pixels).expect("PNG data");
    let channels = info.color_type.samples();
    let pixels = &pixels[..info.buffer_size()];
    let mut colours = std::collections::HashSet::new();
    let mut inked = 0usize;
    for pixel in pixels.chunks(channels) {
        let rgb = &pixel[..3.min(channels)];
        inked += usize::from(rgb.iter().any(|&c| c < 240));
        colours.insert(rgb.to_vec());
    }
    (
        inked as f64 / (pixels.len() / channels) as f64,
        colours.len(),
    )
}

/// A headless Chromium, or `None` (the test then passes, saying so) when there is none and
/// `HOMIE_REQUIRE_CHROMIUM` is not set.
fn chromium() -> Option<Chromium> {
    let Some(binary) = find_chromium() else {
        assert!(
            std::env::var_os("HOMIE_REQUIRE_CHROMIUM").is_none(),
            "HOMIE_REQUIRE_CHROMIUM is set but no chromium is on PATH"
        );
        eprintln!("skipped: no chromium on PATH (Debian: apt-get install chromium)");
        return None;
    };
    Some(Chromium::start(&binary, 1280, 1600).expect("chromium starts"))
}

/// Opens the report `page` (with `fragment`, e.g. `#journal:…`) and waits for its journals.
fn open(browser: &mut Chromium, page: &Path, fragment: &str) {
    browser
        .open(&format!("file://{}{fragment}", page.display()))
        .expect("the page loads");
    let ready = browser.evaluate("window.homieReport.ready").expect("ready");
    assert_eq!(ready, true, "the journals inflate");
}

/// The ids of the task rows shown, in order.
const VISIBLE: &str = "Array.from(document.querySelectorAll('#task-table tbody tr'))\
                       .filter((row) => !row.hidden).map((row) => row.cells[0].textContent)";

/// Types `text` into the filter; the rows then shown.
fn filter(browser: &mut Chromium, text: &str) -> serde_json::Value {
    let script = format!(
        "(() => {{ const f = document.getElementById('filter'); f.value = {text:?}; \
         f.dispatchEvent(new Event('input')); return {VISIBLE}; }})()"
    );
    browser.evaluate(&script).expect("filter")
}

#[test]
fn the_default_run_s_report_works_in_a_real_browser() {
    let Some(mut browser) = chromium() else {
        return;
    };
    let dir = tempfile::tempdir().expect("tempdir");
    let run = dir.path().join("default");
    let config = homie_tests::root().join("config.toml");
    let run_arg = run.display().to_string();
    homie_ok(&[
        "run",
        &config.display().to_string(),
        "--out",
        &run_arg,
        "--quiet",
    ]);
    let out = run.join("report.html");
    let html = report(&[&run], &out);
    assert!(
        html.len() < 5 << 20,
        "{} bytes: the bound is 5 MB",
        html.len()
    );
    for link in links(&html) {
        assert!(!link.contains("://"), "nothing is fetched: {link}");
    }

    open(&mut browser, &out, "");
    let all = filter(&mut browser, "");
    assert_eq!(all.as_array().map(Vec::len), Some(100), "every task");
    assert_eq!(filter(&mut browser, "t042"), serde_json::json!(["t042"]));
    let words = filter(&mut browser, "fridge milk");
    assert!(
        words
            .as_array()
            .is_some_and(|rows| (1..100).contains(&rows.len())),
        "{words}"
    );
    filter(&mut browser, "");
    let sort = format!(
        "(() => {{ const h = document.querySelector('#task-table thead th'); h.click(); h.click(); \
         return {VISIBLE}; }})()"
    );
    let sorted = browser.evaluate(&sort).expect("sort");
    assert_eq!(
        (sorted[0].as_str(), sorted[99].as_str()),
        (Some("t100"), Some("t001"))
    );

    let journal = browser
        .evaluate(
            "(async () => { location.hash = '#journal:0/t042-2'; \
             const dialog = document.getElementById('journal'); \
             for (let i = 0; i < 200 && !dialog.open; i++) await new Promise((r) => setTimeout(r, 25)); \
             const img = dialog.querySelector('img.top-down'); await img.decode(); \
             return [dialog.open, img.naturalWidth, document.getElementById('journal-body').textContent]; })()",
        )
        .expect("the journal opens");
    assert_eq!(journal[0], true, "the dialog is open");
    assert!(
        journal[1].as_u64().is_some_and(|w| w > 0),
        "the picture loads"
    );
    let text = journal[2].as_str().expect("text");
    assert!(
        text.contains("t042 · trial 2") && text.contains("Round 1"),
        "{text}"
    );

    browser
        .evaluate("document.getElementById('journal').close()")
        .expect("close");
    let shot = browser.screenshot().expect("screenshot");
    let saved = Path::new(env!("CARGO_TARGET_TMPDIR")).join("report-screenshot.png");
    std::fs::write(&saved, &shot).expect("screenshot saved");
    let (inked, colours) = ink(&shot);
    assert!(
        inked > 0.02 && colours > 16,
        "{} looks blank: {inked:.3} inked, {colours} colours",
        saved.display()
    );
    assert_eq!(
        browser.page_errors(),
        Vec::<String>::new(),
        "no page errors"
    );
}

#[test]
fn in_a_real_browser_failed_only_keeps_the_tasks_with_a_failed_trial() {
    let Some(mut browser) = chromium() else {
        return;
    };
    let dir = tempfile::tempdir().expect("tempdir");
    let run = small_run(dir.path(), "symbolic", "symbolic", &TASKS, true);
    let out = run.join("report.html");
    report(&[&run], &out);
    open(&mut browser, &out, "");
    let failed_only = format!(
        "(() => {{ document.getElementById('failed-only').click(); const shown = {VISIBLE}; \
         document.getElementById('failed-only').click(); return [shown, {VISIBLE}]; }})()"
    );
    let shown = browser.evaluate(&failed_only).expect("failed only");
    assert_eq!(shown[0], serde_json::json!(["t005", "t011"]));
    assert_eq!(
        shown[1],
        serde_json::json!(TASKS),
        "unticked, every task again"
    );
    assert_eq!(
        browser.page_errors(),
        Vec::<String>::new(),
        "no page errors"
    );
}

#[test]
fn in_a_real_browser_markup_in_an_answer_stays_text() {
    let Some(mut browser) = chromium() else {
        return;
    };
    let dir = tempfile::tempdir().expect("tempdir");
    let hostile = hostile_run(dir.path());
    let out = hostile.join("report.html");
    report(&[&hostile], &out);
    open(&mut browser, &out, "#journal:0/t008-1");
    let shown = browser
        .evaluate(
            "[document.getElementById('journal').open, \
             document.getElementById('journal-body').textContent, typeof window.injected, \
             document.querySelectorAll('#journal-body script, #journal-body b').length]",
        )
        .expect("the journal opens from the link");
    assert_eq!(shown[0], true, "opened from the address's fragment");
    let text = shown[1].as_str().expect("text");
    assert!(
        text.contains("<script>window.injected=2</script>"),
        "{text}"
    );
    assert_eq!(shown[2], "undefined", "no injected script ran");
    assert_eq!(shown[3], 0, "no injected element");
    assert_eq!(
        browser.page_errors(),
        Vec::<String>::new(),
        "no page errors"
    );
}

#[test]
fn a_journal_naming_paths_outside_its_run_links_nothing_there() {
    let dir = tempfile::tempdir().expect("tempdir");
    let run = small_run(dir.path(), "symbolic", "symbolic", &["t001"], true);
    let journal = run.join("journals/t001-1.jsonl");
    let original = std::fs::read_to_string(&journal).expect("journal");
    let renamed = original.replace("\"task_id\":\"t001\"", "\"task_id\":\"../../t001\"");
    std::fs::write(&journal, renamed).expect("journal");
    // Where `images/<task>-1/` would lead with that task id: a picture is there to be found.
    let elsewhere = dir.path().join("t001-1");
    std::fs::create_dir_all(&elsewhere).expect("folder");
    std::fs::write(elsewhere.join("top-down.png"), b"png").expect("picture");
    let html = report(&[&run], &run.join("report.html"));
    let outside: Vec<String> = links(&html)
        .into_iter()
        .filter(|link| !link.starts_with('#') && link.contains(".."))
        .collect();
    assert!(outside.is_empty(), "pictures outside the run: {outside:?}");
    assert!(
        !html.contains("top-down.png"),
        "the renamed trial's picture is not looked for"
    );
    // The split names a folder of the emmoe export: only train and test are taken.
    std::fs::write(
        &journal,
        original.replace("\"split\":\"train\"", "\"split\":\"../../x\""),
    )
    .expect("journal");
    let out = dir.path().join("emmoe");
    let refused = homie(&[
        "export",
        "emmoe",
        &run.display().to_string(),
        "--out",
        &out.display().to_string(),
    ]);
    assert_eq!(refused.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&refused.stderr);
    assert!(
        stderr.contains("t001-1.jsonl") && stderr.contains("split"),
        "{stderr}"
    );
    assert!(!out.exists() && !dir.path().join("x").exists());
}
