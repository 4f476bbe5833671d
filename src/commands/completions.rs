//! `neurointerface completions SHELL` and `neurointerface man [COMMAND] [--dir DIR]`:
//! shell completions (clap_complete) and man pages (clap_mangen) generated
//! from the clap definitions in `cli.rs`, so that they never drift from
//! `--help` (as ripgrep's `rg --generate`).

use std::path::Path;
use std::process::ExitCode;

use anyhow::Context;
use clap::CommandFactory;

use crate::cli::{Cli, CompletionsArgs, ManArgs};

/// The program name the scripts and pages are written for.
const BIN: &str = "neurointerface";

/// Print the completion script of `args.shell` to stdout.
pub fn completions(args: &CompletionsArgs) -> anyhow::Result<ExitCode> {
    let mut command = Cli::command();
    let mut script = Vec::new();
    clap_complete::generate(args.shell, &mut command, BIN, &mut script);
    out!("{}", String::from_utf8_lossy(&script));
    Ok(ExitCode::SUCCESS)
}

/// Print one man page, or with `--dir` write every page there.
pub fn man(args: &ManArgs) -> anyhow::Result<ExitCode> {
    if let Some(dir) = &args.dir {
        for (file, page) in pages()? {
            let path = dir.join(file);
            write_page(&path, &page)?;
            outln!("{}", path.display());
        }
        return Ok(ExitCode::SUCCESS);
    }
    let page = match &args.command {
        None => render(tool_page())?,
        // `subcommand_name` in cli.rs accepted only existing names.
        Some(name) => render(subcommand_page(name).context("no such subcommand")?)?,
    };
    out!("{}", String::from_utf8_lossy(&page));
    Ok(ExitCode::SUCCESS)
}

/// The tool's command for its page. Without clap's `help` subcommand,
/// which is `--help` by another name: the page would otherwise refer to a
/// neurointerface-help(1) that no one writes.
fn tool_page() -> clap::Command {
    Cli::command().disable_help_subcommand(true)
}

/// The command of subcommand `name`, named `neurointerface-NAME` as its
/// page is (the convention of git and cargo: `man neurointerface-run`).
fn subcommand_page(name: &str) -> Option<clap::Command> {
    let cli = Cli::command();
    let sub = cli.find_subcommand(name)?.clone();
    // clap takes an owned name only with its `string` feature; a page is
    // rendered once per process, so the few bytes are leaked instead.
    let full: &'static str = Box::leak(format!("{BIN}-{name}").into_boxed_str());
    // The tool's version (`#[command(version)]` in cli.rs) on every page.
    Some(
        sub.name(full)
            .bin_name(full)
            .version(env!("CARGO_PKG_VERSION")),
    )
}

/// Every page as (file name, roff): the tool's, then one per subcommand.
fn pages() -> anyhow::Result<Vec<(String, Vec<u8>)>> {
    let cli = Cli::command();
    let mut pages = vec![(format!("{BIN}.1"), render(tool_page())?)];
    for sub in cli.get_subcommands() {
        let name = sub.get_name();
        let command = subcommand_page(name).context("a listed subcommand is found")?;
        pages.push((format!("{BIN}-{name}.1"), render(command)?));
    }
    Ok(pages)
}

/// The roff of one page.
fn render(command: clap::Command) -> anyhow::Result<Vec<u8>> {
    let mut page = Vec::new();
    clap_mangen::Man::new(command)
        .render(&mut page)
        .context("cannot render the man page")?;
    Ok(page)
}

/// Write one page, creating its directory.
fn write_page(path: &Path, page: &[u8]) -> anyhow::Result<()> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    crate::atomic::write_bytes_atomically(path, page)
        .with_context(|| format!("cannot write {}", path.display()))
}
