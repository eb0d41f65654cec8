//! Writes the report of a fabricated campaign: `cargo run --release -p blindfold-report
//! --example sample_report -- OUT_DIR [small]` (default: a 22-insertion campaign shaped like the
//! paper's Table 1; `small`: three insertions; or a campaign JSON file). Prints the time taken.

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let out = args.next().ok_or("usage: sample_report OUT_DIR [small | FILE.json]")?;
    let record = match args.next().as_deref() {
        Some("small") => blindfold_report::sample::sample_campaign(),
        Some(file) => blindfold_report::load_campaign(std::path::Path::new(file))?,
        None => blindfold_report::sample::sample_table1_campaign(),
    };
    let t = std::time::Instant::now();
    let summary = blindfold_report::render_report(&record, std::path::Path::new(&out))?;
    println!("{} files in {:.2} s: {}", summary.files.len(), t.elapsed().as_secs_f64(), summary.index.display());
    Ok(())
}
