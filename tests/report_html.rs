//! `report.html` is one self-contained page: no network and no other file, the fronts' data (every case, its
//! metrics exactly as `metrics.json` has them) as JSON in the page, the run's figures inline. Its behaviour in a
//! browser (sort, hover, toggle) is tested in `python/tests/test_report_html.py` with headless Chromium.

mod common;

use common::cli::{r4, tmp, tsbench};

#[test]
fn the_page_holds_every_case_with_its_metrics_and_needs_nothing_else() {
    let out = tmp("html", "page").join("out");
    let (code, _, err) = tsbench(&[
        "run",
        &r4(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--set",
        "sweeps=[]",
        "--set",
        "variants=[]",
        "--set",
        r#"methods=["ns","ts_hd"]"#,
    ]);
    assert_eq!(code, 0, "{err}");
    let page = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(!page.contains("https://") && !page.contains("src=\"") && !page.contains("href=\""));
    let data = page
        .split("<script id=\"front-data\" type=\"application/json\">")
        .nth(1)
        .unwrap()
        .split("</script>")
        .next()
        .unwrap();
    let fronts: serde_json::Value = serde_json::from_str(data).unwrap();
    let metrics: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    let points = fronts[0]["points"].as_array().unwrap();
    assert_eq!(points.len(), metrics.as_object().unwrap().len());
    for p in points {
        let id = p["id"].as_str().unwrap();
        for key in ["cycle_time", "h_mean_sigma", "tau_limit_ratio_max"] {
            assert_eq!(p["metrics"][key], metrics[id][key], "{id} {key}");
        }
    }
    // the run's figures are inline, every one of them
    let svgs = std::fs::read_dir(&out)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .path()
                .extension()
                .is_some_and(|x| x == "svg")
        })
        .count();
    assert!(svgs > 0);
    assert_eq!(page.matches("<figure><figcaption>").count(), svgs);
}
