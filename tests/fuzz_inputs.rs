//! The scene and path parsers never panic: arbitrary text, and valid files with bytes changed,
//! lines dropped or duplicated and numbers replaced, give Ok or a one-line error naming the file.
use proptest::prelude::*;
use seaice::driver::PointPath;
use seaice::scene::load_scene_text;
use std::path::Path;

const SCENE: &str = include_str!("../mpm/schulkes-calc2.toml");
const LEADS: &str = include_str!("../mpm/leads-perpendicular.toml");
const PATH: &str = include_str!("../material-tests/closing.toml");

fn check_scene(text: &str) {
    // a huge grid or point count is refused by the validation, so a successful load stays small
    match load_scene_text(text, Path::new("fuzz.toml"), &[]) {
        Ok(_) => {}
        Err(e) => {
            let m = e.to_string();
            assert!(m.contains("fuzz.toml") && !m.contains('\n'), "{m}");
        }
    }
}

fn check_path(text: &str) {
    if let Err(e) = PointPath::parse(text, Path::new("fuzz-path.toml")) {
        let m = e.to_string();
        assert!(m.contains("fuzz-path.toml") && !m.contains('\n'), "{m}");
    }
}

/// `text` with one of: a byte replaced, a line removed, a line duplicated, a number replaced.
fn mutate(text: &str, kind: u8, at: usize, byte: u8, num: f64) -> String {
    let lines: Vec<&str> = text.lines().collect();
    let li = at % lines.len().max(1);
    match kind % 4 {
        0 => {
            let mut b = text.as_bytes().to_vec();
            if !b.is_empty() {
                let i = at % b.len();
                b[i] = byte;
            }
            String::from_utf8_lossy(&b).into_owned()
        }
        1 => lines
            .iter()
            .enumerate()
            .filter(|(k, _)| *k != li)
            .map(|(_, l)| *l)
            .collect::<Vec<_>>()
            .join("\n"),
        2 => {
            let mut v = lines.clone();
            v.insert(li, lines[li]);
            v.join("\n")
        }
        _ => {
            // replace the first number on the line by `num`
            let mut v: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
            let l = &v[li];
            if let Some(s) = l.find(|c: char| c.is_ascii_digit()) {
                let e = l[s..]
                    .find(|c: char| !(c.is_ascii_digit() || c == '.' || c == 'e' || c == '-'))
                    .map(|e| s + e)
                    .unwrap_or(l.len());
                let n = if num.is_finite() {
                    format!("{num:?}")
                } else if num.is_nan() {
                    "nan".into()
                } else if num > 0.0 {
                    "inf".into()
                } else {
                    "-inf".into()
                };
                v[li] = format!("{}{}{}", &l[..s], n, &l[e..]);
            }
            v.join("\n")
        }
    }
}

fn numbers() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(0.0),
        Just(-1.0),
        Just(1e300),
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        -1e6..1e6f64,
        1e-12..1e-6f64,
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_text_never_panics(s in "\\PC{0,300}") {
        check_scene(&s);
        check_path(&s);
    }

    #[test]
    fn toml_like_text_never_panics(s in "(\\[\\[?(grid|time|ice|lead|leg|output|forcing\\.wind)\\]\\]?\n|[a-z_]{1,12} = (-?[0-9.e]{1,8}|\"[a-z0-9.]{0,8}\"|\\[[0-9., -]{0,20}\\]|true)\n){0,20}") {
        check_scene(&s);
        check_path(&s);
    }

    #[test]
    fn mutated_scenes_never_panic(kind in 0u8..4, at in 0usize..10_000, byte in any::<u8>(), num in numbers()) {
        check_scene(&mutate(SCENE, kind, at, byte, num));
        check_scene(&mutate(LEADS, kind, at, byte, num));
    }

    #[test]
    fn mutated_paths_never_panic(kind in 0u8..4, at in 0usize..10_000, byte in any::<u8>(), num in numbers()) {
        check_path(&mutate(PATH, kind, at, byte, num));
    }
}
