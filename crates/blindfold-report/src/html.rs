//! The `index.html` of a report: a self-contained page (inline CSS, no scripts, no external
//! resources) showing every figure and Table 1 beside the paper's.

use crate::table::paper_row;
use blindfold_core::motion::PrimitiveMotion;
use blindfold_core::paper::PaperInsertion;
use blindfold_core::record::{CampaignRecord, InsertionRecord, Outcome};
use std::fmt::Write as _;

/// A figure as the HTML page shows it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FigureEntry {
    /// Anchor id on the page (letters, digits and `-` only).
    pub anchor: String,
    /// Heading.
    pub title: String,
    /// What the figure shows, one or two sentences.
    pub caption: String,
    /// File name of the SVG, relative to the page.
    pub svg: String,
    /// File name of the PNG, relative to the page.
    pub png: String,
}

/// Escapes text for HTML element content and (double- or single-quoted) attribute values.
pub fn escape_html(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            _ => out.push(c),
        }
    }
    out
}

pub(crate) const CSS: &str = "
body { font-family: 'DejaVu Sans', Verdana, Arial, sans-serif; margin: 2em auto; max-width: 1100px; color: #1a1a1a; padding: 0 1em; }
h1 { font-size: 1.6em; } h2 { font-size: 1.3em; margin-top: 2em; border-bottom: 1px solid #999; }
table { border-collapse: collapse; font-size: 0.85em; margin: 1em 0; }
th, td { border: 1px solid #aaa; padding: 0.2em 0.45em; text-align: right; vertical-align: top; }
th { background: #eee; text-align: center; }
td.l { text-align: left; }
td.paper { color: #555; background: #f6f6f6; }
tr.off td { font-style: italic; }
tr.total td { font-weight: bold; border-top: 2px solid #333; }
.fail { color: #9e1b1b; font-weight: bold; }
figure { margin: 1.5em 0; page-break-inside: avoid; }
figure img { max-width: 100%; height: auto; border: 1px solid #ddd; }
figcaption { font-size: 0.9em; margin-top: 0.3em; }
dl.summary { display: grid; grid-template-columns: max-content auto; gap: 0.2em 1em; }
dl.summary dt { font-weight: bold; } dl.summary dd { margin: 0; }
nav ul { columns: 3; font-size: 0.9em; }
.note { font-size: 0.85em; color: #444; }
.pair { display: flex; gap: 1em; } .pair figure { flex: 1; margin: 0; }
.stack figure { margin: 1em 0; } .stack figure img { width: 100%; }
table.params { font-size: 0.8em; } table.params td { word-break: break-all; }
";

/// Comment for our insertion in the style of the paper's comments column: the learned motions,
/// and for insertions run with learning off the alignment motions made, with counts (`Z+(14)
/// Ry-(3)`).
pub fn our_comment(ins: &InsertionRecord) -> String {
    let learned = ins.learned_motions.iter().map(|m| m.name()).collect::<Vec<_>>().join(", ");
    if ins.learning {
        return learned;
    }
    let mut counts = [0usize; 12];
    for m in ins.trace.iter().filter_map(|s| s.motion) {
        if m.is_alignment() {
            counts[m.index()] += 1;
        }
    }
    let made: Vec<String> = PrimitiveMotion::ALL
        .iter()
        .zip(counts)
        .filter(|(_, c)| *c > 0)
        .map(|(m, c)| format!("{}({c})", m.name()))
        .collect();
    made.join(" ")
}

fn outcome_cell(o: &Outcome) -> String {
    let text = crate::insertion::outcome_text(o);
    if matches!(o, Outcome::Inserted) {
        escape_html(&text)
    } else {
        format!("<span class=\"fail\">{}</span>", escape_html(&text))
    }
}

/// A duration with its unit: seconds to two decimals, or milliseconds / microseconds when it is
/// too small for that (a modern controller decides in microseconds; the paper's took seconds).
pub fn seconds(v: f64) -> String {
    if !v.is_finite() {
        return "-".to_string();
    }
    let a = v.abs();
    if a >= 0.1 || a == 0.0 {
        format!("{v:.2} s")
    } else if a >= 1e-4 {
        format!("{:.2} ms", v * 1e3)
    } else {
        format!("{:.1} \u{b5}s", v * 1e6)
    }
}

fn on_off(b: bool) -> &'static str {
    if b { "ON" } else { "OFF" }
}

fn offset(mm: [f64; 2], deg: f64) -> String {
    format!("({:.2}, {:.2}, {:.1})", mm[0], mm[1], deg)
}

/// The Table 1 comparison as an HTML `<table>`.
pub fn table1_html(record: &CampaignRecord) -> String {
    let paired = record.insertions.iter().any(|i| paper_row(record, i).is_some());
    let mut h = String::new();
    let span = if paired { " colspan=\"2\"" } else { "" };
    let _ = write!(
        h,
        "<table>\n<thead>\n<tr><th rowspan=\"{r}\">Insertion</th><th rowspan=\"{r}\">Geometry</th>\
         <th rowspan=\"{r}\">Offset (&delta;x, &delta;y, &delta;Rz)<br>(mm, mm, &deg;)</th><th{span}>Learning</th>\
         <th{span}>New patterns</th><th{span}>Alignment motions</th><th{span}>Total motions</th>\
         <th{span}>Process. time</th><th rowspan=\"{r}\">Outcome</th><th{span}>Comments</th></tr>\n",
        r = if paired { 2 } else { 1 },
    );
    if paired {
        h.push_str("<tr>");
        for _ in 0..6 {
            h.push_str("<th>ours</th><th>paper</th>");
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</thead>\n<tbody>\n");
    let mut sums = [0.0f64; 4];
    let mut paper_sums = [0.0f64; 4];
    for ins in &record.insertions {
        let paper = paper_row(record, ins);
        let _ = write!(h, "<tr{}>", if ins.learning { "" } else { " class=\"off\"" });
        let mut offset_text = offset(ins.offset_mm, ins.offset_deg);
        if let Some(p) = paper
            && (p.offset_mm != ins.offset_mm || p.offset_deg != ins.offset_deg || p.geometry != ins.geometry)
        {
            offset_text.push_str(&format!(" [paper: {} {}]", p.geometry, offset(p.offset_mm, p.offset_deg)));
        }
        let _ = write!(
            h,
            "<td>{}</td><td class=\"l\">{}</td><td class=\"l\">{}</td>",
            ins.index,
            escape_html(ins.geometry.name()),
            escape_html(&offset_text)
        );
        let ours =
            [ins.new_patterns as f64, ins.alignment_motions as f64, ins.total_motions as f64, ins.processing_time_s];
        let theirs: Option<[f64; 4]> = paper.map(|p: &PaperInsertion| {
            [p.new_patterns as f64, p.alignment_motions as f64, p.total_motions as f64, p.processing_time_s]
        });
        let cell = |h: &mut String, ours: &str, theirs: Option<&str>| {
            let _ = write!(h, "<td>{}</td>", escape_html(ours));
            if paired {
                let _ = write!(h, "<td class=\"paper\">{}</td>", escape_html(theirs.unwrap_or("")));
            }
        };
        cell(&mut h, on_off(ins.learning), paper.map(|p| on_off(p.learning)));
        for k in 0..4 {
            sums[k] += ours[k];
            let fmt = |v: f64| if k == 3 { seconds(v) } else { format!("{v:.0}") };
            let t = theirs.map(|t| {
                paper_sums[k] += t[k];
                fmt(t[k])
            });
            cell(&mut h, &fmt(ours[k]), t.as_deref());
        }
        let _ = write!(h, "<td class=\"l\">{}</td>", outcome_cell(&ins.outcome));
        let _ = write!(h, "<td class=\"l\">{}</td>", escape_html(&our_comment(ins)));
        if paired {
            let _ = write!(h, "<td class=\"l paper\">{}</td>", escape_html(paper.map_or("", |p| p.comments)));
        }
        h.push_str("</tr>\n");
    }
    let _ = write!(h, "<tr class=\"total\"><td class=\"l\" colspan=\"3\">Total</td><td></td>");
    if paired {
        h.push_str("<td></td>");
    }
    for k in 0..4 {
        let fmt = |v: f64| if k == 3 { seconds(v) } else { format!("{v:.0}") };
        let _ = write!(h, "<td>{}</td>", fmt(sums[k]));
        if paired {
            let _ = write!(h, "<td class=\"paper\">{}</td>", fmt(paper_sums[k]));
        }
    }
    let successes = record.insertions.iter().filter(|i| i.success).count();
    let _ = write!(h, "<td class=\"l\">{successes}/{} inserted</td><td></td>", record.insertions.len());
    if paired {
        h.push_str("<td></td>");
    }
    h.push_str("</tr>\n</tbody>\n</table>\n");
    h
}

/// Insertions 14 (learning on) and 15 (learning off, PKB only) side by side, as the paper's
/// Figs. 10 and 11 compare them, when the campaign replays Table 1 and has both.
fn expertise_pair(record: &CampaignRecord, figures: &[FigureEntry]) -> Option<String> {
    if record.protocol != crate::table::TABLE1_PROTOCOL {
        return None;
    }
    let entry = |index: usize| {
        let pos = record.insertions.iter().position(|i| i.index == index)?;
        let stem = crate::Figure::Insertion(pos).file_stem(record);
        figures.iter().find(|f| f.anchor == stem)
    };
    let (on, off) = (entry(14)?, entry(15)?);
    let mut h = String::from(
        "<section id=\"expertise\">\n<h2>Expertise test: insertion 14 (learning on) and 15 (learning off) \
         (cf. Figs. 10 and 11)</h2>\n<p class=\"note\">Same offset; 15 runs on the PKB with learning inhibited \
         (paper section 7.1).</p>\n<div class=\"stack\">\n",
    );
    for (f, what) in [(on, "Insertion 14, learning on"), (off, "Insertion 15, learning off (PKB only)")] {
        let _ = writeln!(
            h,
            "<figure><a href=\"#{}\"><img src=\"{}\" alt=\"{}\" width=\"{}\" height=\"{}\"></a>\
             <figcaption>{}</figcaption></figure>",
            escape_html(&f.anchor),
            escape_html(&f.svg),
            escape_html(&f.title),
            crate::FIGURE_SIZE.0,
            crate::FIGURE_SIZE.1,
            escape_html(what)
        );
    }
    h.push_str("</div>\n</section>\n");
    Some(h)
}

/// Every leaf of a JSON value as a dotted key and its value (`network.rho_a_bar` = `0.999`);
/// arrays of numbers stay on one line.
fn flatten(prefix: &str, v: &serde_json::Value, out: &mut Vec<(String, String)>) {
    match v {
        serde_json::Value::Object(m) => {
            for (k, v) in m {
                let key = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
                flatten(&key, v, out);
            }
        }
        serde_json::Value::String(s) => out.push((prefix.to_string(), s.clone())),
        serde_json::Value::Null => out.push((prefix.to_string(), "none".to_string())),
        other => out.push((prefix.to_string(), other.to_string())),
    }
}

fn parameter_table(title: &str, v: &serde_json::Value) -> String {
    let mut rows = Vec::new();
    flatten("", v, &mut rows);
    let mut h = format!(
        "<table class=\"params\">\n<thead><tr><th colspan=\"2\">{}</th></tr></thead>\n<tbody>\n",
        escape_html(title)
    );
    for (k, v) in rows {
        let _ = writeln!(
            h,
            "<tr><td class=\"l\"><code>{}</code></td><td class=\"l\">{}</td></tr>",
            escape_html(&k),
            escape_html(&v)
        );
    }
    h.push_str("</tbody>\n</table>\n");
    h
}

/// The section that says how the record was made: tool, version, command line and every
/// parameter of the controller and the cell; or that the record does not say.
pub fn parameters_html(record: &CampaignRecord) -> String {
    let mut h = String::from("<section id=\"parameters\">\n<h2>How this campaign was run</h2>\n");
    let Some(run) = &record.run else {
        h.push_str(
            "<p class=\"note\">This record does not say how it was made (it was written before records carried \
             their configuration, or by a program that gave none): its parameters are unknown.</p>\n</section>\n",
        );
        return h;
    };
    let started = match run.started_unix_s {
        Some(t) => format!("{t:.0} s after the Unix epoch"),
        None if run.deterministic => "not recorded (--deterministic)".to_string(),
        None => "not recorded".to_string(),
    };
    let _ = write!(
        h,
        "<dl class=\"summary\">\n<dt>Program</dt><dd>{} {}</dd>\n<dt>Command line</dt><dd><code>{}</code></dd>\n\
         <dt>Started</dt><dd>{}</dd>\n<dt>PKB</dt><dd>{}</dd>\n</dl>\n",
        escape_html(&run.tool),
        escape_html(&run.tool_version),
        escape_html(&run.command_line.join(" ")),
        escape_html(&started),
        escape_html(run.pkb.as_deref().unwrap_or("not recorded")),
    );
    h.push_str("<div class=\"pair\">\n<div>\n");
    h.push_str(&parameter_table("Controller (the --config file's keys, defaults filled in)", &run.controller));
    h.push_str("</div>\n<div>\n");
    h.push_str(&parameter_table("Cell", &run.cell));
    h.push_str("</div>\n</div>\n</section>\n");
    h
}

/// One figure's section of a page: heading, the SVG, its caption and links to both files.
pub(crate) fn figure_section(f: &FigureEntry) -> String {
    format!(
        "<section id=\"{a}\">\n<h2>{t}</h2>\n<figure>\n<img src=\"{svg}\" alt=\"{t}\" width=\"{w}\" height=\"{hh}\" loading=\"lazy\">\n\
         <figcaption>{c} <a href=\"{svg}\">SVG</a> &middot; <a href=\"{png}\">PNG</a></figcaption>\n</figure>\n</section>\n",
        a = escape_html(&f.anchor),
        t = escape_html(&f.title),
        svg = escape_html(&f.svg),
        png = escape_html(&f.png),
        c = escape_html(&f.caption),
        w = crate::FIGURE_SIZE.0,
        hh = crate::FIGURE_SIZE.1,
    )
}

/// The whole page.
pub fn index_html(record: &CampaignRecord, figures: &[FigureEntry]) -> String {
    let mut h = String::new();
    let title = format!("Blindfold campaign report: {} (seed {})", record.protocol, record.seed);
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n<title>{}</title>\n<style>{CSS}</style>\n</head>\n<body>\n<h1>{}</h1>\n",
        escape_html(&title),
        escape_html(&title)
    );
    let successes = record.insertions.iter().filter(|i| i.success).count();
    let time: f64 = record.insertions.iter().map(|i| i.processing_time_s).sum();
    let _ = write!(
        h,
        "<dl class=\"summary\">\n<dt>Protocol</dt><dd>{}</dd>\n<dt>Seed</dt><dd>{}</dd>\n\
         <dt>Insertions</dt><dd>{} ({} inserted)</dd>\n<dt>PKB patterns</dt><dd>{}</dd>\n\
         <dt>Patterns learned</dt><dd>{}</dd>\n<dt>Controller processing time</dt><dd>{}</dd>\n\
         <dt>Record schema</dt><dd>{}</dd>\n</dl>\n",
        escape_html(&record.protocol),
        record.seed,
        record.insertions.len(),
        successes,
        record.pkb.len(),
        record.learned.len(),
        seconds(time),
        record.schema_version
    );
    h.push_str("<nav><h2>Contents</h2><ul>\n<li><a href=\"#parameters\">How this campaign was run</a></li>\n<li><a href=\"#table1\">Table 1</a></li>\n");
    if expertise_pair(record, figures).is_some() {
        h.push_str("<li><a href=\"#expertise\">Expertise test (insertions 14 and 15)</a></li>\n");
    }
    for f in figures {
        let _ = writeln!(h, "<li><a href=\"#{}\">{}</a></li>", escape_html(&f.anchor), escape_html(&f.title));
    }
    h.push_str("</ul></nav>\n");
    h.push_str(&parameters_html(record));
    h.push_str("<h2 id=\"table1\">Table 1: insertion results</h2>\n");
    let paired = record.insertions.iter().any(|i| paper_row(record, i).is_some());
    if paired {
        h.push_str(
            "<p class=\"note\">Each numeric column shows ours beside the paper's (grey), matched by insertion \
             number. The paper's processing times are for a 100 MHz Pentium; ours are for this machine's \
             controller only (predict, select, learn; no settling, no motion). Rows in italics ran with \
             learning off. Our comments list the motions learned, and for learning-off insertions the \
             alignment motions made, with counts.</p>\n",
        );
    } else {
        h.push_str(
            "<p class=\"note\">This campaign does not replay the paper's Table 1 protocol, so only our \
             results are shown. Rows in italics ran with learning off.</p>\n",
        );
    }
    h.push_str(&table1_html(record));
    if let Some(pair) = expertise_pair(record, figures) {
        h.push_str(&pair);
    }
    for f in figures {
        h.push_str(&figure_section(f));
    }
    h.push_str(
        "<p class=\"note\">Written by <code>blindfold report</code>. Reproduces the figures of Lopez-Juarez \
                &amp; Howarth (Figs. 7, 10&ndash;13) from a campaign record.</p>\n</body>\n</html>\n",
    );
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn durations_keep_their_significant_digits() {
        assert_eq!(seconds(5.17), "5.17 s");
        assert_eq!(seconds(0.0), "0.00 s");
        assert_eq!(seconds(0.012), "12.00 ms");
        assert_eq!(seconds(4.1e-5), "41.0 \u{b5}s");
    }

    #[test]
    fn escapes_markup_and_quotes() {
        assert_eq!(
            escape_html(r#"<b a="1">Tom & 'Jerry'</b>"#),
            "&lt;b a=&quot;1&quot;&gt;Tom &amp; &#39;Jerry&#39;&lt;/b&gt;"
        );
        assert_eq!(escape_html("Z+(14) Ry-(3)"), "Z+(14) Ry-(3)");
    }
}
