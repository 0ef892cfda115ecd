//! The asset corpus ships with the repository (`assets/corpus/`): every file `SHA256SUMS.txt`
//! names is present with its checksum, and no file is there that the list does not name, so a
//! clone that lost or altered a file (a Git LFS pointer, a line-ending filter, a partial copy)
//! fails here rather than as a puzzling import error elsewhere.

#![allow(clippy::unwrap_used)]

use std::collections::BTreeSet;
use std::path::Path;

use sha2::{Digest, Sha256};

/// The files besides the checked ones: the list itself and the manifest that describes them.
const UNSUMMED: [&str; 2] = ["MANIFEST.md", "SHA256SUMS.txt"];

fn files_below(dir: &Path, root: &Path, out: &mut BTreeSet<String>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            files_below(&path, root, out);
        } else {
            out.insert(path.strip_prefix(root).unwrap().to_string_lossy().replace('\\', "/"));
        }
    }
}

#[test]
fn every_corpus_file_is_present_with_its_checksum() {
    let corpus = relief_core::test_support::corpus_dir();
    let list = std::fs::read_to_string(corpus.join("SHA256SUMS.txt")).unwrap();
    let mut listed = BTreeSet::new();
    let mut wrong = Vec::new();
    for (n, line) in list.lines().enumerate().filter(|(_, l)| !l.trim().is_empty()) {
        // `sha256sum` writes "<64 hex digits>  <path>" (a `*` before the path in binary mode).
        let (sum, name) = line.split_once(char::is_whitespace).unwrap_or_else(|| panic!("line {}: {line:?}", n + 1));
        let name = name.trim_start().trim_start_matches('*').trim_start_matches("./");
        assert_eq!(sum.len(), 64, "SHA256SUMS.txt line {}: {line:?}", n + 1);
        listed.insert(name.to_string());
        match std::fs::read(corpus.join(name)) {
            Ok(bytes) => {
                let actual: String = Sha256::digest(&bytes).iter().map(|b| format!("{b:02x}")).collect();
                if actual != sum.to_ascii_lowercase() {
                    wrong.push(format!("{name}: sha256 {actual}, the list says {sum}"));
                }
            }
            Err(e) => wrong.push(format!("{name}: {e}")),
        }
    }
    assert!(wrong.is_empty(), "corpus files missing or changed:\n{}", wrong.join("\n"));
    // 179 files at the corpus's arrival in the repository; a list that shrank would pass the
    // loop above with fewer files checked.
    assert!(listed.len() >= 179, "SHA256SUMS.txt lists only {} files", listed.len());

    let mut present = BTreeSet::new();
    files_below(&corpus, &corpus, &mut present);
    let unlisted: Vec<_> = present.iter().filter(|f| !listed.contains(*f) && !UNSUMMED.contains(&f.as_str())).collect();
    assert!(unlisted.is_empty(), "corpus files that SHA256SUMS.txt does not list: {unlisted:?}");
}
