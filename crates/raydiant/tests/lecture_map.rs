//! `docs/lecture.md` maps the lecture's formulas to the functions that implement them and the
//! tests that check them: every file it links must exist, and every function, type or test it
//! names must be defined in the file it links (so a rename or a move shows here, not in a
//! student's dead link).

mod common;

#[test]
fn every_link_of_the_lecture_map_names_what_its_file_defines() {
    let root = common::root();
    let doc = std::fs::read_to_string(root.join("docs/lecture.md")).unwrap();
    let mut checked = 0;
    // links of the form [`Name`](path) or [`Type::name`](path) or [text](path)
    let mut rest = doc.as_str();
    while let Some(open) = rest.find('[') {
        rest = &rest[open + 1..];
        let Some(close) = rest.find("](") else { break };
        let text = &rest[..close];
        let after = &rest[close + 2..];
        let Some(end) = after.find(')') else { break };
        let target = &after[..end];
        rest = &after[end..];
        if !target.starts_with("../") {
            continue;
        }
        let path = root.join("docs").join(target);
        assert!(path.exists(), "{text} -> {target}: no such file");
        let name = text.trim_matches('`');
        if name.ends_with(".toml") || !text.starts_with('`') {
            checked += 1;
            continue;
        }
        let item = name.rsplit("::").next().unwrap();
        let src = std::fs::read_to_string(&path).unwrap();
        let defined = ["fn", "struct", "enum"].iter().any(|kw| {
            [
                format!("{kw} {item}("),
                format!("{kw} {item}<"),
                format!("{kw} {item} {{"),
                format!("{kw} {item};"),
            ]
            .iter()
            .any(|pat| src.contains(pat.as_str()))
        });
        assert!(defined, "{name} is not defined in {target}");
        // and a method is inside an impl of its type
        if let Some((ty, _)) = name.split_once("::") {
            assert!(
                src.contains(&format!("impl {ty} "))
                    || src.contains(&format!("impl {ty}<"))
                    || src.contains(&format!("for {ty} ")),
                "{name}: no impl of {ty} in {target}"
            );
        }
        checked += 1;
    }
    assert!(checked > 50, "{checked} links checked");
}
