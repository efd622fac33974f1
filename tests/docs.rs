//! Every JSON example in docs/scenario.md is a valid scenario (the documentation cannot drift
//! from what the validator accepts).

#[test]
fn scenario_doc_examples_validate() {
    let text =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/scenario.md")).unwrap();
    let mut n = 0;
    for block in text.split("```json").skip(1) {
        let json = block.split("```").next().unwrap();
        let req = pontoon::request::parse_request(json).unwrap_or_else(|e| panic!("{e}\n{json}"));
        req.validate().unwrap_or_else(|e| panic!("{e}\n{json}"));
        n += 1;
    }
    assert!(n >= 6, "expected an example per vehicle model, found {n}");
}
