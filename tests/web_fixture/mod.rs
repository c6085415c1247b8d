//! The committed demo child for the wasm tests (`tests/web*.rs`): the browser has no file
//! system, so the files are compiled in.
#![allow(dead_code)] // each wasm test file uses its own part

use js_sys::{Object, Reflect};
use kneeload::input::MemorySource;
use wasm_bindgen::JsValue;

/// Every file of `fixtures/demo-child`, by name.
pub const FIXTURE: [(&str, &str); 8] = [
    ("README.md", include_str!("../../fixtures/demo-child/README.md")),
    ("emg.txt", include_str!("../../fixtures/demo-child/emg.txt")),
    ("forceplates.txt", include_str!("../../fixtures/demo-child/forceplates.txt")),
    ("kinetics.txt", include_str!("../../fixtures/demo-child/kinetics.txt")),
    ("kneeload-plates.json", include_str!("../../fixtures/demo-child/kneeload-plates.json")),
    ("kneeload.json", include_str!("../../fixtures/demo-child/kneeload.json")),
    ("motion.txt", include_str!("../../fixtures/demo-child/motion.txt")),
    ("static.txt", include_str!("../../fixtures/demo-child/static.txt")),
];

/// A demo file's text by name.
pub fn fixture_text(name: &str) -> &'static str {
    FIXTURE.iter().find(|(n, _)| *n == name).unwrap_or_else(|| panic!("no fixture {name}")).1
}

/// The demo files as the library's in-memory source.
pub fn fixture_source() -> MemorySource {
    MemorySource { files: FIXTURE.iter().map(|(n, t)| (n.to_string(), t.to_string())).collect(), ..Default::default() }
}

/// The demo files as the page passes them: an object file name -> text.
pub fn fixture_object() -> Object {
    let o = Object::new();
    for (n, t) in FIXTURE {
        Reflect::set(&o, &JsValue::from_str(n), &JsValue::from_str(t)).unwrap();
    }
    o
}

/// A field of a JS object.
pub fn field(v: &JsValue, key: &str) -> JsValue {
    Reflect::get(v, &JsValue::from_str(key)).unwrap()
}
