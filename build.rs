//! Generates everything that depends on the variable table `modelDescription/variables.toml`:
//! `modelDescription.xml`, the Rust variable table and value-reference dispatch, the model's
//! enumerations and parameter defaults, `documentation/index.html` and the README's variable
//! table. One source, so value references, start values and the GUID can never drift apart.

#[path = "modelDescription/gen/table.rs"]
mod table;

#[path = "modelDescription/gen/xml.rs"]
mod xml;

#[path = "modelDescription/gen/rust.rs"]
mod rust;

#[path = "modelDescription/gen/docs.rs"]
mod docs;

use std::path::PathBuf;

fn main() {
    let table_path = "modelDescription/variables.toml";
    let notes_path = "modelDescription/notes.toml";
    println!("cargo:rerun-if-changed={table_path}");
    println!("cargo:rerun-if-changed={notes_path}");
    println!("cargo:rerun-if-changed=modelDescription/gen");

    let table = match table::Table::load(table_path) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("error in {table_path}: {e}");
            std::process::exit(1);
        }
    };
    let notes = match docs::Notes::load(notes_path) {
        Ok(n) => n,
        Err(e) => {
            eprintln!("error in {notes_path}: {e}");
            std::process::exit(1);
        }
    };

    let guid = xml::guid(&table);
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    let write = |name: &str, text: String| {
        std::fs::write(out.join(name), text).unwrap_or_else(|e| panic!("writing {name}: {e}"));
    };
    write(
        "modelDescription.xml",
        xml::model_description(&table, &guid),
    );
    write("model_types.rs", rust::model_types(&table));
    write("binding.rs", rust::binding(&table, &guid));
    write("index.html", docs::html(&table, &notes, &guid));
    write("variables.md", docs::markdown_table(&table));
}
