//! End-to-end tests of the report: files, their content, the page's links, errors.

use blindfold_core::motion::PrimitiveMotion;
use blindfold_core::record::CampaignRecord;
use blindfold_report::sample::sample_campaign;
use blindfold_report::{FIGURE_SIZE, Figure, ImageFormat, ReportError, parse_campaign, render_figure, render_report};
use std::collections::BTreeSet;
use std::path::Path;

/// The whole of Table 1 as the paper's controller runs it on the simulator (a megabyte of trace:
/// run here, once per test binary, rather than committed).
fn sample_table1_campaign() -> CampaignRecord {
    static RECORD: std::sync::OnceLock<CampaignRecord> = std::sync::OnceLock::new();
    RECORD
        .get_or_init(|| {
            use blindfold_nnc::{CampaignOptions, NncConfig, Pkb, Protocol, run_campaign};
            let cfg = NncConfig::paper();
            let mut cell = blindfold_sim::SimCell::new(blindfold_sim::SimConfig::default()).unwrap();
            let options = CampaignOptions { seed: 1, ..Default::default() };
            let mut r =
                run_campaign(&mut cell, &cfg, &Pkb::shipped().unwrap(), &Protocol::table1(), &options, |_| {}).unwrap();
            r.strip_timings();
            r
        })
        .clone()
}

/// The colours of the six component traces, as plotters writes them in SVG.
const TRACE_COLOURS: [&str; 6] = ["#0A1A40", "#D03A20", "#F0A020", "#7B2A8F", "#3A9F8A", "#B8E0F0"];

fn svg_doc(bytes: &[u8]) -> String {
    let text = String::from_utf8(bytes.to_vec()).expect("SVG is UTF-8");
    roxmltree::Document::parse(&text).unwrap_or_else(|e| panic!("SVG does not parse: {e}"));
    text
}

fn texts(svg: &str) -> Vec<String> {
    let doc = roxmltree::Document::parse(svg).unwrap();
    doc.descendants().filter(|n| n.has_tag_name("text")).map(|n| n.text().unwrap_or("").trim().to_string()).collect()
}

fn elements<'a>(doc: &'a roxmltree::Document<'a>, tag: &str) -> Vec<roxmltree::Node<'a, 'a>> {
    doc.descendants().filter(|n| n.has_tag_name(tag)).collect()
}

fn png_size(path: &Path) -> (u32, u32) {
    let decoder = png::Decoder::new(std::fs::File::open(path).unwrap());
    let mut reader = decoder.read_info().unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    (info.width, info.height)
}

/// Every `src="..."` and `href="..."` value of an HTML page.
fn references(html: &str) -> Vec<String> {
    let mut out = Vec::new();
    for attr in ["src=\"", "href=\""] {
        let mut rest = html;
        while let Some(i) = rest.find(attr) {
            rest = &rest[i + attr.len()..];
            let end = rest.find('"').expect("closed attribute");
            out.push(rest[..end].to_string());
            rest = &rest[end..];
        }
    }
    out
}

#[test]
fn a_small_campaign_produces_every_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("nested/report");
    let record = sample_campaign();
    let summary = render_report(&record, &out).unwrap();
    let names: BTreeSet<String> =
        summary.files.iter().map(|p| p.file_name().unwrap().to_string_lossy().into_owned()).collect();
    let mut expected = BTreeSet::from(["index.html".to_string()]);
    for stem in
        ["pkb", "learned-patterns", "pattern-space", "learning-curves", "insertion-01", "insertion-02", "insertion-03"]
    {
        expected.insert(format!("{stem}.svg"));
        expected.insert(format!("{stem}.png"));
    }
    assert_eq!(names, expected);
    for f in &summary.files {
        assert!(f.is_file() && std::fs::metadata(f).unwrap().len() > 0, "{}", f.display());
    }
    // No temporary files are left behind.
    let listed: BTreeSet<String> =
        std::fs::read_dir(&out).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert_eq!(listed, expected);
    assert_eq!(summary.index, out.join("index.html"));
}

#[test]
fn every_svg_parses_and_every_png_has_the_stated_size() {
    let dir = tempfile::tempdir().unwrap();
    let summary = render_report(&sample_campaign(), dir.path()).unwrap();
    let mut svgs = 0;
    let mut pngs = 0;
    for f in &summary.files {
        match f.extension().and_then(|e| e.to_str()) {
            Some("svg") => {
                let text = svg_doc(&std::fs::read(f).unwrap());
                let doc = roxmltree::Document::parse(&text).unwrap();
                let root = doc.root_element();
                assert_eq!(root.attribute("width"), Some(FIGURE_SIZE.0.to_string().as_str()));
                assert_eq!(root.attribute("height"), Some(FIGURE_SIZE.1.to_string().as_str()));
                svgs += 1;
            }
            Some("png") => {
                assert_eq!(png_size(f), FIGURE_SIZE, "{}", f.display());
                pngs += 1;
            }
            _ => {}
        }
    }
    assert_eq!((svgs, pngs), (7, 7));
    assert_eq!(FIGURE_SIZE, (1000, 700));
}

#[test]
fn pkb_figure_labels_all_twelve_motions() {
    let record = sample_campaign();
    let svg = svg_doc(&render_figure(&record, Figure::Pkb, ImageFormat::Svg).unwrap());
    let labels = texts(&svg);
    for m in PrimitiveMotion::ALL {
        assert!(labels.iter().any(|t| t == m.name()), "no label {m} in {labels:?}");
    }
    for c in ["fx", "fy", "fz", "mx", "my", "mz"] {
        assert!(labels.iter().any(|t| t == c), "no legend {c}");
    }
    assert!(labels.iter().any(|t| t.contains("Primitive knowledge base")), "title");
    assert!(labels.iter().any(|t| t.contains("scaled component")), "y axis label");
    // Each taught pattern has at least its pushed component clearly off 0.5 (a real PKB has small
    // cross-talk in the others too).
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let tall_bars = elements(&doc, "rect")
        .iter()
        .filter(|r| TRACE_COLOURS.iter().any(|c| r.attribute("fill") == Some(*c)))
        .filter(|r| r.attribute("height").and_then(|h| h.parse::<f64>().ok()).is_some_and(|h| h > 2.0))
        .count();
    // ... plus the six legend swatches.
    assert!((12 + 6..=72 + 6).contains(&tall_bars), "{tall_bars}");
}

#[test]
fn insertion_figures_have_six_traces_and_mark_learning_and_error_stops() {
    let record = sample_campaign();
    let svg_of = |pos| svg_doc(&render_figure(&record, Figure::Insertion(pos), ImageFormat::Svg).unwrap());
    for pos in 0..3 {
        let svg = svg_of(pos);
        let doc = roxmltree::Document::parse(&svg).unwrap();
        let polylines = elements(&doc, "polyline");
        let n_points = record.insertions[pos].trace.len();
        for c in TRACE_COLOURS {
            let trace = polylines
                .iter()
                .filter(|p| p.attribute("stroke") == Some(c))
                .find(|p| p.attribute("points").is_some_and(|pts| pts.split_whitespace().count() >= n_points));
            assert!(trace.is_some(), "insertion {pos}: no trace polyline in {c}");
        }
        let labels = texts(&svg);
        for axis in ["force (N)", "moment (N m)", "motion step", "motion commanded"] {
            assert!(labels.iter().any(|t| t == axis), "insertion {pos}: no axis label {axis}");
        }
    }
    // Learning events: a triangle per learned step, beside the one in the legend.
    let learned_markers = |svg: &str| {
        let doc = roxmltree::Document::parse(svg).unwrap();
        elements(&doc, "polygon").iter().filter(|p| p.attribute("fill") == Some("#1B7A3A")).count()
    };
    for pos in 0..3 {
        let learned = record.insertions[pos].trace.iter().filter(|s| s.learned).count();
        assert!(learned > 0, "the paper's controller learns in each of the three");
        assert_eq!(learned_markers(&svg_of(pos)), 1 + learned, "insertion {pos}");
        // All three inserted: no stop is annotated.
        assert!(!texts(&svg_of(pos)).iter().any(|t| t.starts_with("stopped")), "insertion {pos}");
    }
    // An error-zone stop is annotated.
    let mut stopped = record.clone();
    let last = stopped.insertions.last_mut().unwrap();
    last.outcome = blindfold_core::record::Outcome::ErrorZone { force: 53.4, limit: 53.4 };
    last.success = false;
    let svg = svg_doc(&render_figure(&stopped, Figure::Insertion(2), ImageFormat::Svg).unwrap());
    assert!(texts(&svg).iter().any(|t| t == "stopped: error zone"));
}

#[test]
fn knowledge_figures_show_the_learned_patterns() {
    let record = sample_campaign();
    assert_eq!(record.learned.len(), 3);
    let x_plus = record.learned.iter().filter(|p| p.motion == PrimitiveMotion::XPlus).count();
    assert_eq!(x_plus, 3, "the paper's controller learns X+ in each of the first three insertions");
    let svg = svg_doc(&render_figure(&record, Figure::LearnedPatterns, ImageFormat::Svg).unwrap());
    let labels = texts(&svg);
    assert!(labels.iter().any(|t| t == "X+ (3)"), "{labels:?}");
    let svg = svg_doc(&render_figure(&record, Figure::PatternSpace, ImageFormat::Svg).unwrap());
    let labels = texts(&svg);
    assert!(labels.iter().any(|t| t.starts_with("PC1 (")) && labels.iter().any(|t| t.starts_with("PC2 (")));
    assert!(labels.iter().any(|t| t == "learned X+ (3)"), "{labels:?}");
    let doc = roxmltree::Document::parse(&svg).unwrap();
    // 12 big PKB markers (radius 8) plus the one in the legend (radius 7).
    let big = elements(&doc, "circle").iter().filter(|c| c.attribute("r") == Some("8")).count();
    assert_eq!(big, 12);
    let svg = svg_doc(&render_figure(&record, Figure::LearningCurves, ImageFormat::Svg).unwrap());
    let labels = texts(&svg);
    for l in ["alignment motions", "total motions", "new patterns", "paper (Table 1)", "insertion"] {
        assert!(labels.iter().any(|t| t == l), "no {l} in {labels:?}");
    }
}

#[test]
fn an_empty_campaign_still_renders() {
    let mut record = sample_campaign();
    record.learned.clear();
    record.insertions.clear();
    record.protocol = "custom".into();
    let dir = tempfile::tempdir().unwrap();
    let summary = render_report(&record, dir.path()).unwrap();
    assert_eq!(summary.files.len(), 4 * 2 + 1);
    let svg = svg_doc(&render_figure(&record, Figure::LearnedPatterns, ImageFormat::Svg).unwrap());
    assert!(texts(&svg).iter().any(|t| t.contains("no patterns were learned")));
    assert!(matches!(
        render_figure(&record, Figure::Insertion(0), ImageFormat::Png),
        Err(ReportError::NoSuchInsertion { position: 0, count: 0 })
    ));
}

#[test]
fn insertion_files_never_overwrite_each_other() {
    let mut record = sample_campaign();
    let stems = |r: &CampaignRecord| -> Vec<String> {
        (0..r.insertions.len()).map(|p| Figure::Insertion(p).file_stem(r)).collect()
    };
    assert_eq!(stems(&record), ["insertion-01", "insertion-02", "insertion-03"]);
    record.insertions[2].index = 120;
    assert_eq!(stems(&record), ["insertion-001", "insertion-002", "insertion-120"]);
    record.insertions[2].index = 1;
    assert_eq!(stems(&record), ["insertion-01", "insertion-02", "insertion-03"], "duplicate indices: by position");
}

#[test]
fn the_page_references_only_files_that_exist() {
    let dir = tempfile::tempdir().unwrap();
    let summary = render_report(&sample_campaign(), dir.path()).unwrap();
    let html = std::fs::read_to_string(&summary.index).unwrap();
    let refs = references(&html);
    let mut files = 0;
    for r in &refs {
        if let Some(anchor) = r.strip_prefix('#') {
            assert!(html.contains(&format!("id=\"{anchor}\"")), "dangling anchor {r}");
            continue;
        }
        assert!(!r.contains("://") && !r.starts_with('/'), "external or absolute reference {r}");
        assert!(dir.path().join(r).is_file(), "missing {r}");
        files += 1;
    }
    // Every figure is shown (img src) and linked as SVG and PNG.
    assert_eq!(files, 7 * 3);
    assert!(!html.contains("<script") && !html.contains("<link"), "self-contained page");
    // Table 1: ours beside the paper's, matched by index (paper row 1 has 58 total motions).
    assert!(html.contains("<th>ours</th><th>paper</th>"));
    assert!(html.contains("<td class=\"paper\">58</td>"));
    assert!(html.contains("X+, X-, Y-"), "paper comment of row 1");
}

#[test]
fn a_full_table1_report_pairs_insertions_14_and_15() {
    let dir = tempfile::tempdir().unwrap();
    let summary = render_report(&sample_table1_campaign(), dir.path()).unwrap();
    let html = std::fs::read_to_string(&summary.index).unwrap();
    assert!(html.contains("id=\"expertise\""));
    let section = &html[html.find("id=\"expertise\"").unwrap()..];
    let section = &section[..section.find("</section>").unwrap()];
    assert!(section.contains("src=\"insertion-14.svg\"") && section.contains("src=\"insertion-15.svg\""));
    // Each figure of the pair at the page's full width, one above the other: no flex row (which gave each half the
    // width), and the images stretched to the column.
    let style = &html[html.find("<style>").unwrap()..html.find("</style>").unwrap()];
    let classes: Vec<&str> = section
        .split("class=\"")
        .skip(1)
        .map(|c| c.split('"').next().unwrap())
        .filter(|c| style.contains(&format!(".{c} ")))
        .collect();
    assert!(!classes.is_empty(), "the pair's layout is styled");
    for c in &classes {
        for rule in style.split('}').filter(|r| r.contains(&format!(".{c} ")) || r.contains(&format!(".{c}{{"))) {
            assert!(!rule.contains("flex") && !rule.contains("grid") && !rule.contains("columns"), "{c}: {rule}");
        }
    }
    assert!(classes.iter().any(|c| style.contains(&format!(".{c} figure img {{ width: 100%; }}"))), "{classes:?}");
    assert_eq!(section.matches("<figure>").count(), 2);
    for r in references(&html) {
        match r.strip_prefix('#') {
            Some(anchor) => assert!(html.contains(&format!("id=\"{anchor}\"")), "dangling anchor {r}"),
            None => assert!(dir.path().join(&r).is_file(), "missing {r}"),
        }
    }
}

#[test]
fn other_protocols_show_ours_only() {
    let mut record = sample_campaign();
    record.protocol = "sweep".into();
    let dir = tempfile::tempdir().unwrap();
    let summary = render_report(&record, dir.path()).unwrap();
    let html = std::fs::read_to_string(&summary.index).unwrap();
    assert!(!html.contains("class=\"paper\""));
    assert!(!html.contains("<th>paper</th>"));
    assert!(!html.contains("id=\"expertise\""));
}

#[test]
fn text_from_the_record_is_escaped() {
    let mut record = sample_campaign();
    record.protocol = "<script>alert('x')</script> & \"more\"".into();
    if let Some(i) = record.insertions.last_mut() {
        i.outcome = blindfold_core::record::Outcome::CellFault(blindfold_core::record::CellFault {
            kind: blindfold_core::FaultKind::RobotLinkLost,
            message: "<b>link</b> lost & found".into(),
        });
    }
    let dir = tempfile::tempdir().unwrap();
    let summary = render_report(&record, dir.path()).unwrap();
    let html = std::fs::read_to_string(&summary.index).unwrap();
    assert!(!html.contains("<script>") && !html.contains("<b>link"));
    assert!(html.contains("&lt;script&gt;alert(&#39;x&#39;)&lt;/script&gt; &amp; &quot;more&quot;"));
    assert!(html.contains("&lt;b&gt;link&lt;/b&gt; lost &amp; found"));
    // The SVGs stay well-formed with such text in them too.
    for f in summary.files.iter().filter(|f| f.extension().is_some_and(|e| e == "svg")) {
        svg_doc(&std::fs::read(f).unwrap());
    }
}

#[test]
fn an_unwritable_directory_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("a-file");
    std::fs::write(&file, "x").unwrap();
    let err = render_report(&sample_campaign(), &file.join("report")).unwrap_err();
    assert!(matches!(err, ReportError::CreateDir { .. }), "{err:?}");
    assert!(err.to_string().contains("cannot create report directory"), "{err}");
    // The cause is the source, said once in a chain, not repeated in the message.
    let cause = std::error::Error::source(&err).expect("the I/O error is the source").to_string();
    assert!(!err.to_string().contains(&cause), "{err} repeats its source {cause}");
    // The out path exists but is a file.
    let err = render_report(&sample_campaign(), &file).unwrap_err();
    assert!(matches!(err, ReportError::CreateDir { .. } | ReportError::Write { .. }), "{err:?}");
}

#[test]
fn campaign_json_round_trips_and_bad_json_is_rejected() {
    let record = sample_campaign();
    let json = serde_json::to_string_pretty(&record).unwrap();
    let back: CampaignRecord = parse_campaign(&json, "run.json").unwrap();
    // (Compared with serde_json's own reading: its default float parser is not exact to the bit.)
    assert_eq!(back, serde_json::from_str::<CampaignRecord>(&json).unwrap());
    assert_eq!(back.insertions.len(), record.insertions.len());

    let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
    v["schema_version"] = serde_json::json!(2);
    let err = parse_campaign(&v.to_string(), "run.json").unwrap_err();
    assert!(matches!(err, ReportError::UnsupportedSchemaVersion { .. }), "{err:?}");
    assert!(err.to_string().contains("run.json: campaign record schema_version 2 is not supported"), "{err}");

    v.as_object_mut().unwrap().remove("schema_version");
    assert!(matches!(parse_campaign(&v.to_string(), "x"), Err(ReportError::MissingSchemaVersion { .. })));

    let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
    v["insertions"] = serde_json::json!("none");
    assert!(matches!(parse_campaign(&v.to_string(), "x"), Err(ReportError::Schema { .. })));
    assert!(matches!(parse_campaign("[1, 2", "x"), Err(ReportError::Json { .. })));
    assert!(matches!(parse_campaign("[1, 2]", "x"), Err(ReportError::MissingSchemaVersion { .. })));
}

#[test]
fn a_full_campaign_renders_every_figure() {
    // (No timing here: a wall-clock bound in a test fails on a loaded machine and proves nothing
    // on a fast one. `examples/sample_report` prints how long the 22-insertion report takes.)
    let record = sample_table1_campaign();
    assert_eq!(record.insertions.len(), 22);
    let dir = tempfile::tempdir().unwrap();
    let summary = render_report(&record, dir.path()).unwrap();
    assert_eq!(summary.files.len(), (4 + 22) * 2 + 1);
    assert!(summary.files.iter().all(|f| f.is_file()), "{:?}", summary.files);
}

/// `(x, text)` of every SVG text element.
fn placed_texts(svg: &str) -> Vec<(f64, String)> {
    let doc = roxmltree::Document::parse(svg).unwrap();
    doc.descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| {
            (
                n.attribute("x").and_then(|x| x.parse().ok()).unwrap_or(f64::NAN),
                n.text().unwrap_or("").trim().to_string(),
            )
        })
        .collect()
}

#[test]
fn learning_curves_legend_names_learning_off_only_when_some_insertion_ran_off() {
    let record = sample_table1_campaign();
    let svg = svg_doc(&render_figure(&record, Figure::LearningCurves, ImageFormat::Svg).unwrap());
    assert!(texts(&svg).iter().any(|t| t.contains("learning OFF")), "insertions 15 and 16 ran with learning off");
    let record = sample_campaign();
    assert!(record.insertions.iter().all(|i| i.learning));
    let svg = svg_doc(&render_figure(&record, Figure::LearningCurves, ImageFormat::Svg).unwrap());
    assert!(!texts(&svg).iter().any(|t| t.contains("learning OFF")), "nothing ran off: {:?}", texts(&svg));
}

#[test]
fn learning_curves_geometry_labels_never_overlap_on_a_random_campaign() {
    use blindfold_core::Geometry;
    let mut record = sample_table1_campaign();
    record.protocol = "random".into();
    // A geometry change at almost every insertion, as a random protocol draws them.
    let cycle = [Geometry::Circular, Geometry::Square, Geometry::RadiusedSquare, Geometry::Square];
    for (k, i) in record.insertions.iter_mut().enumerate() {
        i.geometry = cycle[k % cycle.len()];
    }
    let svg = svg_doc(&render_figure(&record, Figure::LearningCurves, ImageFormat::Svg).unwrap());
    let names: Vec<String> = cycle.iter().map(|g| g.to_string()).collect();
    let mut labels: Vec<(f64, String)> = placed_texts(&svg).into_iter().filter(|(_, t)| names.contains(t)).collect();
    labels.sort_by(|a, b| a.0.total_cmp(&b.0));
    for w in labels.windows(2) {
        // 13 px text: at least 6 px a character.
        assert!(w[1].0 - w[0].0 >= 6.0 * w[0].1.len() as f64, "{:?} overlaps {:?}", w[0], w[1]);
    }
    // A Table 1 campaign, three long runs of one geometry, still names all three.
    let svg = svg_doc(&render_figure(&sample_table1_campaign(), Figure::LearningCurves, ImageFormat::Svg).unwrap());
    let t = texts(&svg);
    for name in &names[..3] {
        assert!(t.contains(name), "{name} missing: {t:?}");
    }
}

#[test]
fn the_page_states_how_the_campaign_was_run() {
    let dir = tempfile::tempdir().unwrap();
    let summary = render_report(&sample_campaign(), dir.path()).unwrap();
    let html = std::fs::read_to_string(&summary.index).unwrap();
    let section = &html[html.find("id=\"parameters\"").expect("a parameters section")..];
    let section = &section[..section.find("</section>").unwrap()];
    // The controller's keys, as the --config file names them, and the simulator's.
    for needle in
        ["network.rho_a_bar", "policy.kind", "paper", "selection.learning_ratio", "sim.parts", "--deterministic"]
    {
        assert!(section.contains(needle), "no {needle} in {section}");
    }
    // A record that does not say is reported as such, not left silent.
    let mut old = sample_campaign();
    old.run = None;
    let summary = render_report(&old, dir.path()).unwrap();
    let html = std::fs::read_to_string(&summary.index).unwrap();
    assert!(html.contains("its parameters are unknown"));
}

#[test]
fn learning_curves_mark_failed_insertions_only_when_one_failed() {
    let alert = |svg: &str| svg.to_ascii_uppercase().matches("#9E1B1B").count();
    let mut record = sample_campaign();
    assert!(record.insertions.iter().all(|i| i.success), "the sample inserts every time");
    let svg = svg_doc(&render_figure(&record, Figure::LearningCurves, ImageFormat::Svg).unwrap());
    assert!(!texts(&svg).iter().any(|t| t == "failed"), "{:?}", texts(&svg));
    assert_eq!(alert(&svg), 0);
    record.insertions[1].success = false;
    record.insertions[1].outcome = blindfold_core::record::Outcome::StepBudgetExhausted { budget: 300 };
    let svg = svg_doc(&render_figure(&record, Figure::LearningCurves, ImageFormat::Svg).unwrap());
    assert!(texts(&svg).iter().any(|t| t == "failed"), "{:?}", texts(&svg));
    assert!(alert(&svg) >= 2, "the legend's mark and the insertion's");
}

/// `(x, y, font size, text)` of every SVG text element.
fn placed_texts_xy(svg: &str) -> Vec<(f64, f64, f64, String)> {
    let doc = roxmltree::Document::parse(svg).unwrap();
    let num = |n: &roxmltree::Node, a: &str| n.attribute(a).and_then(|v| v.trim_end_matches("px").parse().ok());
    doc.descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| {
            (
                num(&n, "x").unwrap_or(f64::NAN),
                num(&n, "y").unwrap_or(f64::NAN),
                num(&n, "font-size").unwrap_or(f64::NAN),
                n.text().unwrap_or("").trim().to_string(),
            )
        })
        .collect()
}

#[test]
fn every_learned_group_keeps_its_count_inside_the_plot_and_columns_share_one_width() {
    // The paper's controller on Table 1 learns X+, X-, Y+ and a single Y- last: that one-column
    // group at the right edge lost its count (and its label ran off the plot) before.
    let record = sample_table1_campaign();
    let svg = svg_doc(&render_figure(&record, Figure::LearnedPatterns, ImageFormat::Svg).unwrap());
    let doc = roxmltree::Document::parse(&svg).unwrap();
    // The zero line spans the plotting area.
    let zero = elements(&doc, "polyline")
        .into_iter()
        .find(|p| p.attribute("stroke") == Some("#1A1A1A") && p.attribute("points").is_some())
        .expect("zero line");
    let xs: Vec<f64> = zero
        .attribute("points")
        .unwrap()
        .split_whitespace()
        .map(|pt| pt.split(',').next().unwrap().parse().unwrap())
        .collect();
    let (left, right) = (xs.iter().copied().fold(f64::MAX, f64::min), xs.iter().copied().fold(f64::MIN, f64::max));
    let placed = placed_texts_xy(&svg);
    let mut groups = 0;
    for m in PrimitiveMotion::ALL {
        let n = record.learned.iter().filter(|p| p.motion == m).count();
        if n == 0 {
            continue;
        }
        groups += 1;
        let label = format!("{} ({n})", m.name());
        let (x, _, size, _) = placed.iter().find(|t| t.3 == label).unwrap_or_else(|| panic!("no label {label}"));
        // Centred text; DejaVu Sans averages well under 0.65 em a character.
        let half = 0.65 * size * label.chars().count() as f64 / 2.0;
        assert!(x - half >= left && x + half <= right, "{label} at {x} ±{half} leaves the plot [{left}, {right}]");
    }
    assert!(groups >= 4, "the sample learns four motions");
    let widths: BTreeSet<i64> = elements(&doc, "rect")
        .iter()
        .filter(|r| TRACE_COLOURS.iter().any(|c| r.attribute("fill") == Some(*c)))
        .filter(|r| r.attribute("y").and_then(|y| y.parse::<f64>().ok()).is_some_and(|y| y > 60.0))
        .map(|r| r.attribute("width").unwrap().parse::<f64>().unwrap().round() as i64)
        .collect();
    assert!(widths.len() <= 2, "bars of one width (±1 px of rounding): {widths:?}");
}

#[test]
fn pattern_space_labels_overlap_neither_each_other_nor_the_prototypes() {
    // The shipped PKB has prototypes a few pixels apart (Y+ and Rx-, X+ and Ry+, X- and Ry-) and
    // three on one spot (Z-, Rz+, Rz-): labels at a fixed offset were printed under a neighbour's
    // marker or over each other.
    let records = [sample_campaign(), blindfold_report::sample::sample_random_campaign(), sample_table1_campaign()];
    for record in &records {
        let svg = svg_doc(&render_figure(record, Figure::PatternSpace, ImageFormat::Svg).unwrap());
        let doc = roxmltree::Document::parse(&svg).unwrap();
        let names: Vec<&str> = PrimitiveMotion::ALL.iter().map(|m| m.name()).collect();
        // Top-left anchored text: the box is x..x+width, y..y+size; DejaVu Sans is at least
        // half an em a character for these names.
        let labels: Vec<(String, [f64; 4])> = placed_texts_xy(&svg)
            .into_iter()
            .filter(|t| names.contains(&t.3.as_str()))
            .map(|(x, y, size, t)| {
                let w = 0.5 * size * t.chars().count() as f64;
                (t, [x, y, x + w, y + size])
            })
            .collect();
        assert_eq!(labels.len(), 12, "{labels:?}");
        let markers: Vec<[f64; 4]> = elements(&doc, "circle")
            .iter()
            .filter(|c| c.attribute("r") == Some("8"))
            .map(|c| {
                let (x, y): (f64, f64) =
                    (c.attribute("cx").unwrap().parse().unwrap(), c.attribute("cy").unwrap().parse().unwrap());
                [x - 8.0, y - 8.0, x + 8.0, y + 8.0]
            })
            .collect();
        assert_eq!(markers.len(), 12);
        let overlap = |a: &[f64; 4], b: &[f64; 4]| a[0] < b[2] && b[0] < a[2] && a[1] < b[3] && b[1] < a[3];
        for (i, (name, a)) in labels.iter().enumerate() {
            for (other, b) in &labels[..i] {
                assert!(!overlap(a, b), "{}: label {name} {a:?} overlaps label {other} {b:?}", record.protocol);
            }
            for m in &markers {
                assert!(!overlap(a, m), "{}: label {name} {a:?} covers a prototype at {m:?}", record.protocol);
            }
        }
    }
}

/// A failed insertion of the shape the paper's controller makes on some random offsets: a few
/// steps of search, then Y+ and Y- in turn until the 300-step budget is spent.
fn three_hundred_step_failure() -> CampaignRecord {
    let mut record = sample_campaign();
    record.insertions.truncate(1);
    let ins = &mut record.insertions[0];
    let real = ins.trace.clone();
    ins.trace = (0..300)
        .map(|k| {
            let mut s = real[k.min(real.len() - 1)].clone();
            if k >= 12 {
                s = real[12 + k % 2].clone();
                s.motion = Some(if k % 2 == 0 { PrimitiveMotion::YPlus } else { PrimitiveMotion::YMinus });
                s.learned = false;
            }
            s.step = k;
            s.zone = blindfold_core::record::Zone::Recall;
            s
        })
        .collect();
    ins.trace.last_mut().unwrap().wrench_after = real.last().unwrap().wrench_after;
    ins.outcome = blindfold_core::record::Outcome::StepBudgetExhausted { budget: 300 };
    ins.success = false;
    ins.total_motions = 300;
    record
}

#[test]
fn a_300_step_trace_thins_its_marks_and_says_so() {
    let record = three_hundred_step_failure();
    let svg = svg_doc(&render_figure(&record, Figure::Insertion(0), ImageFormat::Svg).unwrap());
    let doc = roxmltree::Document::parse(&svg).unwrap();
    // The lines keep every step.
    for c in TRACE_COLOURS {
        let full = elements(&doc, "polyline").iter().any(|p| {
            p.attribute("stroke") == Some(c)
                && p.attribute("points").is_some_and(|pts| pts.split_whitespace().count() >= 300)
        });
        assert!(full, "no full trace in {c}");
    }
    // Markers: about 30 a trace (plus the legend's), not 300. The dot of fx is a circle of its colour.
    let fx_dots = elements(&doc, "circle").iter().filter(|c| c.attribute("fill") == Some(TRACE_COLOURS[0])).count();
    assert!((2..=32).contains(&fx_dots), "{fx_dots} fx markers");
    // The motion panel: a strip per motion and run, not a bar per step (plus the two legend swatches).
    let motion_rects = elements(&doc, "rect")
        .iter()
        .filter(|r| ["#0A1A40", "#F0A020", "#1A1A1A"].contains(&r.attribute("fill").unwrap_or("")))
        .count();
    assert!(motion_rects <= 30, "{motion_rects} motion marks");
    let note = texts(&svg).into_iter().find(|t| t.starts_with("300 steps:")).expect("a note of the thinning");
    assert!(note.contains("markers every") && note.contains("bins of"), "{note}");

    // A short insertion keeps a bar per step and says nothing of thinning.
    let record = sample_campaign();
    let svg = svg_doc(&render_figure(&record, Figure::Insertion(0), ImageFormat::Svg).unwrap());
    assert!(!texts(&svg).iter().any(|t| t.contains("markers every")));
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let bars = elements(&doc, "rect")
        .iter()
        .filter(|r| ["#0A1A40", "#F0A020"].contains(&r.attribute("fill").unwrap_or("")))
        .count();
    let moves =
        record.insertions[0].trace.iter().filter(|s| s.motion.is_some_and(|m| m != PrimitiveMotion::ZMinus)).count();
    // ... plus the two motion swatches of the legend.
    assert_eq!(bars, moves + 2, "a bar per step");
}
