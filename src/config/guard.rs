//! Bounds on input, checked before serde parses anything (issue 10 §4, §5):
//! a size limit, a nesting limit, and no YAML tags or aliases.
//!
//! - **Size.** An input file (run configuration, experiment, rules file)
//!   is at most [`MAX_INPUT_BYTES`] = 1 MiB. The largest shipped experiment is
//!   a few kB; 1 MiB holds about 100,000 axis values, far beyond any grid
//!   that can run (see `experiment::MAX_CELLS`), while a file of 50 MB (ten
//!   million numbers) would take 25 s and 2 GB to parse. The size is read
//!   from the file's metadata, so a large file is refused without being read.
//! - **Depth.** At most [`MAX_DEPTH`] = 32 nested collections (lists and
//!   mappings, block or flow). A run configuration nests 5 deep at most
//!   (`controller.nn.training.right.amplitude`), an experiment 7; deeper
//!   input is a mistake or an attack, and YAML parsers recurse on it (a
//!   160 kB `[[[[…]]]]` took 23 s before the parser's own limit refused it).
//!   The depth is found by a streaming pass over the YAML events that stops
//!   at the first collection too deep, so refusing costs microseconds.
//! - **Tags** (`!custom`, `!!str`) are refused: the schema gives every key
//!   its type, and a tag would silently change how a value is read.
//! - **Aliases** (`*name`, and with them merge keys `<<: *name`) are
//!   refused: an alias hides the value's real shape from the checks (a
//!   10-element list reached through one was reported as of length 0) and
//!   lets a tiny file expand into a huge tree. Write the value out; anchors
//!   (`&name`) alone are harmless and allowed.
//!
//! Each refusal names the file, the line and column, the key path and the
//! limit.

use std::io::Read;
use std::path::Path;

use yaml_rust2::parser::{Event, Parser};

use super::source_map::Builder;
use super::{ConfigError, Location, Problem};

/// Largest input file accepted, in bytes (1 MiB).
pub const MAX_INPUT_BYTES: u64 = 1 << 20;

/// Most collections (lists, mappings) nested in one another.
pub const MAX_DEPTH: usize = 32;

/// Read `path` as UTF-8 text of at most [`MAX_INPUT_BYTES`], refusing a
/// larger file from its size alone, and check it with [`check_yaml`].
pub(crate) fn read_input(path: &Path) -> Result<String, ConfigError> {
    let file = path.display().to_string();
    let unreadable = |e: &std::io::Error| ConfigError::unreadable(&file, e);
    let handle = open_input(path).map_err(|e| unreadable(&e))?;
    let declared = handle.metadata().map_err(|e| unreadable(&e))?.len();
    if declared > MAX_INPUT_BYTES {
        return Err(too_large(&file, declared));
    }
    // The metadata of a pipe or a growing file may understate it: read one
    // byte more than allowed, at most.
    let mut bytes = Vec::new();
    handle
        .take(MAX_INPUT_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| unreadable(&e))?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(too_large(&file, bytes.len() as u64));
    }
    let text = String::from_utf8(bytes).map_err(|e| {
        let error = std::io::Error::new(std::io::ErrorKind::InvalidData, e);
        unreadable(&error)
    })?;
    check_yaml(&text, &file)?;
    Ok(text)
}

/// Open an input file without ever blocking in the open: a FIFO that no
/// process writes would otherwise hang the command for ever. The open is
/// made with `O_NONBLOCK` (`atomic::open_without_waiting`, as for the files
/// the tool reads back); a FIFO or pipe then has the flag cleared again,
/// so a written pipe (`run <(cat x.yaml)`) is read to its end, while a FIFO
/// nobody writes reads as empty (and the empty file is then refused for
/// what it lacks). A directory is refused here, by name.
fn open_input(path: &Path) -> std::io::Result<std::fs::File> {
    use std::os::fd::AsRawFd;
    use std::os::unix::fs::FileTypeExt;
    let (handle, kind) = crate::atomic::open_without_waiting(path)?;
    if kind.is_dir() {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "a directory, not a file",
        ));
    }
    if kind.is_fifo() || kind.is_char_device() || kind.is_socket() {
        let fd = handle.as_raw_fd();
        // SAFETY: `fd` is the open descriptor `handle` owns; F_GETFL and
        // F_SETFL read and set its status flags and touch no memory.
        let cleared = unsafe {
            let flags = libc::fcntl(fd, libc::F_GETFL);
            flags >= 0 && libc::fcntl(fd, libc::F_SETFL, flags & !libc::O_NONBLOCK) >= 0
        };
        if !cleared {
            return Err(std::io::Error::last_os_error());
        }
    }
    Ok(handle)
}

fn too_large(file: &str, bytes: u64) -> ConfigError {
    refusal(
        file,
        None,
        String::new(),
        format!(
            "the file is {bytes} bytes; input files are limited to {MAX_INPUT_BYTES} bytes (1 MiB)"
        ),
    )
}

fn refusal(file: &str, location: Option<Location>, path: String, message: String) -> ConfigError {
    ConfigError {
        file: file.to_string(),
        problems: vec![Problem {
            location,
            path,
            message,
        }],
    }
}

/// Refuse YAML `text` (named `file` in the message) that is larger than
/// [`MAX_INPUT_BYTES`], nests deeper than [`MAX_DEPTH`], or holds a tag or
/// an alias. A syntax error is left for the parser proper to report.
pub(crate) fn check_yaml(text: &str, file: &str) -> Result<(), ConfigError> {
    if text.len() as u64 > MAX_INPUT_BYTES {
        return Err(too_large(file, text.len() as u64));
    }
    flow_depth(text, file)?;
    let mut parser = Parser::new_from_str(text);
    let mut builder = Builder::default();
    loop {
        let Ok((event, mark)) = parser.next_token() else {
            return Ok(());
        };
        let location = Some(Location {
            line: mark.line(),
            column: mark.col() + 1,
        });
        let fail = |path: String, message: String| Err(refusal(file, location, path, message));
        match &event {
            Event::StreamEnd => return Ok(()),
            Event::SequenceStart(_, tag) | Event::MappingStart(_, tag) => {
                let path = builder.next_path(None);
                if tag.is_some() {
                    return fail(path, tag_message(tag.as_ref()));
                }
                if builder.depth() >= MAX_DEPTH {
                    return fail(path, depth_message());
                }
            }
            Event::Scalar(text, style, _, tag) => {
                let path = builder.next_path(Some(text));
                if tag.is_some() {
                    return fail(path, tag_message(tag.as_ref()));
                }
                let plain = matches!(style, yaml_rust2::scanner::TScalarStyle::Plain);
                if plain && text == "<<" && builder.expects_key() {
                    return fail(path, ALIAS_MESSAGE.to_string());
                }
            }
            Event::Alias(_) => return fail(builder.next_path(None), ALIAS_MESSAGE.to_string()),
            _ => {}
        }
        use yaml_rust2::parser::MarkedEventReceiver;
        builder.on_event(event, mark);
    }
}

/// A byte scan for flow nesting (`[`, `{`), done first: the YAML scanner
/// looks ahead through a whole flow collection before it emits its start,
/// so the event pass alone would read all of a `[[[[…]]]]` first. Quoted
/// scalars and comments are skipped; outside a flow collection, a bracket
/// counts only where a node can start (at the start of a line or after
/// `: `, `- `, `? `), not inside a plain scalar (`note: see [1]`).
fn flow_depth(text: &str, file: &str) -> Result<(), ConfigError> {
    let bytes = text.as_bytes();
    let (mut depth, mut line, mut line_start) = (0usize, 1usize, 0usize);
    // Whether a node may start here (only tracked outside flow collections).
    let mut node_start = true;
    let mut i = 0;
    while i < bytes.len() {
        let b = bytes[i];
        let after_space = i == 0 || matches!(bytes[i - 1], b' ' | b'\t' | b'\n' | b'\r');
        match b {
            b'\n' => {
                line += 1;
                line_start = i + 1;
                node_start = true;
            }
            b'#' if after_space => {
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
                continue;
            }
            b'\'' | b'"' if depth > 0 || node_start => {
                // A quoted scalar: skip to its closing quote ('' and \" escape).
                i += 1;
                while i < bytes.len() {
                    match bytes[i] {
                        b'\n' => {
                            line += 1;
                            line_start = i + 1;
                        }
                        b'\\' if b == b'"' => i += 1,
                        c if c == b => {
                            if b == b'\'' && bytes.get(i + 1) == Some(&b'\'') {
                                i += 1;
                            } else {
                                break;
                            }
                        }
                        _ => {}
                    }
                    i += 1;
                }
                node_start = false;
            }
            b'[' | b'{' if depth > 0 || node_start => {
                depth += 1;
                // The top-level mapping or list holding this one is a level too.
                if depth >= MAX_DEPTH {
                    let location = Location {
                        line,
                        column: text[line_start..i].chars().count() + 1,
                    };
                    return Err(refusal(
                        file,
                        Some(location),
                        String::new(),
                        depth_message(),
                    ));
                }
            }
            b']' | b'}' if depth > 0 => depth -= 1,
            b' ' | b'\t' | b'\r' => {}
            b':' | b'-' | b'?' if depth == 0 => {
                let next = bytes.get(i + 1).copied();
                node_start = matches!(next, None | Some(b' ' | b'\t' | b'\n' | b'\r'));
            }
            _ if depth == 0 => node_start = false,
            _ => {}
        }
        i += 1;
    }
    Ok(())
}

fn depth_message() -> String {
    format!("lists and mappings nest more than {MAX_DEPTH} deep; at most {MAX_DEPTH} are allowed")
}

const ALIAS_MESSAGE: &str =
    "YAML aliases (`*name`) and merge keys (`<<`) are not supported: write the value out in full";

fn tag_message(tag: Option<&yaml_rust2::parser::Tag>) -> String {
    let shown = tag.map_or_else(String::new, |t| format!("`{}{}` ", t.handle, t.suffix));
    format!("YAML tags ({shown}) are not supported: write a plain value (every key's type is fixed by the schema)")
        .replace("( ", "(")
        .replace(" )", ")")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn refused(text: &str) -> Problem {
        let shown: String = text.chars().take(200).collect();
        check_yaml(text, "f.yaml")
            .expect_err(&shown)
            .problems
            .remove(0)
    }

    #[test]
    fn ordinary_documents_pass() {
        let text = "a: {b: [1, 2, [3, {c: d}]]}\nlist:\n  - x: 1\n  - - 2\n    - 3\nanchor: &a 5\n";
        check_yaml(text, "f.yaml").unwrap();
        // A syntax error is the parser's to report.
        check_yaml("a: [1, 2\n", "f.yaml").unwrap();
    }

    #[test]
    fn exactly_the_depth_limit_passes_and_one_more_is_refused() {
        let nest = |n: usize| format!("kp: {}1{}\n", "[".repeat(n), "]".repeat(n));
        // The top mapping is one level: 31 lists inside it make 32.
        check_yaml(&nest(MAX_DEPTH - 1), "f.yaml").unwrap();
        let p = refused(&nest(MAX_DEPTH));
        assert!(p.message.contains("more than 32 deep"), "{}", p.message);
        assert_eq!(
            p.location,
            Some(Location {
                line: 1,
                column: 36
            })
        );
        // Brackets inside quoted or plain scalars and comments do not count.
        let noise = "[".repeat(40);
        let text = format!(
            "a: '{noise}'\nb: \"{noise}\"\nc: x{noise}\n# {noise}\nd: [\"{noise}\", '{noise}']\n"
        );
        check_yaml(&text, "f.yaml").unwrap();
        // Block nesting counts alike.
        let block: String = (0..40)
            .map(|i| format!("{}k{i}:\n", "  ".repeat(i)))
            .collect();
        let p = refused(&format!("{block}{}v: 1\n", "  ".repeat(40)));
        assert!(p.path.starts_with("k0.k1.k2"), "{}", p.path);
        assert!(p.message.contains("32"), "{}", p.message);
    }

    #[test]
    fn a_deep_list_of_160_kb_is_refused_at_once() {
        let n = 80_000;
        let text = format!("kp: {}{}\n", "[".repeat(n), "]".repeat(n));
        let p = refused(&text);
        assert!(p.message.contains("more than 32 deep"), "{}", p.message);
    }

    #[test]
    fn tags_are_refused_with_their_key_path() {
        let p = refused("sim:\n  dt: !custom 0.01\n");
        assert_eq!(p.path, "sim.dt");
        assert_eq!(p.location.unwrap().line, 2);
        assert!(p.message.contains("`!custom`"), "{}", p.message);
        let p = refused("grid:\n  robot.mass: !!seq [1, 2]\n");
        assert_eq!(p.path, "grid.robot.mass");
        let p = refused("a: [1, !x {b: 2}]\n");
        assert_eq!(p.path, "a[1]");
    }

    #[test]
    fn aliases_and_merge_keys_are_refused() {
        let p = refused("a: &l [1, 2, 3]\nb:\n  kp: *l\n");
        assert_eq!(p.path, "b.kp");
        assert_eq!(p.location.unwrap().line, 3);
        assert!(p.message.contains("aliases"), "{}", p.message);
        let p = refused("base: &b {sim: {dt: 0.01}}\nother:\n  <<: {x: 1}\n");
        assert_eq!(p.path, "other.<<");
        // A quoted "<<" is an ordinary key; so is "<<" as a value.
        check_yaml("a: {'<<': 1, b: <<}\n", "f.yaml").unwrap();
    }

    #[test]
    fn text_over_the_size_limit_is_refused() {
        let text = format!("a: \"{}\"\n", "x".repeat(MAX_INPUT_BYTES as usize));
        let p = refused(&text);
        assert!(p.message.contains("1048576 bytes (1 MiB)"), "{}", p.message);
    }
}
