//! Signed permits: an Ed25519 signature over a canonical serialisation of everything a permit
//! promises, and over its revocation.
//!
//! The signed [`PermitDocument`] is rebuilt from the stored row every time it is checked, so a
//! changed column (a widened speed band, a later `valid_until`, a row inserted by hand) no
//! longer matches its signature and `check` refuses the permit. The coverage that `check`
//! applies is signed as the exact JSON stored, so nothing `check` relies on is unsigned.
//!
//! Canonical form: JSON with object keys sorted (byte order), no whitespace, numbers as
//! serde_json prints them (shortest round-trip form), prefixed by a domain tag
//! (`pontoon-permit/1\n` or `pontoon-permit-revocation/1\n`) so a revocation signature can
//! never pass for a permit's. The key pair lives in a file outside the database
//! ([`Signer::load_or_create`], mode 0600); `GET /v1/permit-signing-key` publishes the public half
//! and `pontoon permits verify` checks an exported permit offline with it.

use std::io::Write;
use std::path::Path;

use base64::Engine;
use ed25519_dalek::{Signature, Signer as _, SigningKey, VerifyingKey};
use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::permit::VehicleIdentity;
use crate::store::PermitRecord;

pub const PERMIT_FORMAT: &str = "pontoon-permit/1";
pub const REVOCATION_FORMAT: &str = "pontoon-permit-revocation/1";
/// The solver version every permit names (this build's crate version).
pub const SOLVER_VERSION: &str = env!("CARGO_PKG_VERSION");

const B64: base64::engine::GeneralPurpose = base64::engine::general_purpose::STANDARD;

/// A closed interval.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Band {
    pub min: f64,
    pub max: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BridgeId {
    pub id: String,
    /// [`crate::permit::bridge_hash`] of the bridge as assessed.
    pub hash: Option<String>,
}

/// Everything a permit promises, as signed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PermitDocument {
    pub format: String,
    pub permit_id: String,
    pub assessment_id: String,
    pub bridge: BridgeId,
    pub vehicle: VehicleIdentity,
    pub condition: Option<String>,
    pub speed_kmh: Band,
    pub spacing_m: f64,
    pub max_vehicles: i64,
    pub eccentricity_m: Band,
    pub current_ms: Band,
    pub freeboard_utilisation: f64,
    pub freeboard_limit: f64,
    /// The coverage `check` applies (speed grid, vehicle counts, …), exactly as stored.
    pub coverage: Value,
    pub issued_at: String,
    pub valid_until: String,
    pub solver_version: String,
}

impl PermitDocument {
    /// The document a stored permit row stands for.
    pub fn from_record(p: &PermitRecord) -> Result<Self, String> {
        let coverage = parse_strict(&p.coverage_json).map_err(|e| format!("coverage: {e}"))?;
        let bridge_hash = coverage
            .get("bridge_hash")
            .and_then(Value::as_str)
            .map(str::to_string);
        let condition = coverage
            .get("condition")
            .and_then(Value::as_str)
            .map(str::to_string);
        Ok(Self {
            format: PERMIT_FORMAT.into(),
            permit_id: p.id.clone(),
            assessment_id: p.assessment_id.clone(),
            bridge: BridgeId {
                id: p.bridge_key.clone(),
                hash: bridge_hash,
            },
            vehicle: VehicleIdentity {
                id: p.vehicle_id.clone(),
                label: p.vehicle_label.clone(),
                class: p.vehicle_class.clone(),
            },
            condition,
            speed_kmh: Band {
                min: p.min_speed_kmh,
                max: p.max_speed_kmh,
            },
            spacing_m: p.spacing_m,
            max_vehicles: p.max_vehicles,
            eccentricity_m: Band {
                min: p.min_eccentricity_m,
                max: p.max_eccentricity_m,
            },
            current_ms: Band {
                min: p.min_current_ms,
                max: p.max_current_ms,
            },
            freeboard_utilisation: p.freeboard_utilisation,
            freeboard_limit: p.freeboard_limit,
            coverage,
            issued_at: p.issued_at.clone(),
            valid_until: p.valid_until.clone(),
            solver_version: p.seal.solver_version.clone().unwrap_or_default(),
        })
    }
}

/// A signed statement that a permit no longer holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RevocationDocument {
    pub format: String,
    pub permit_id: String,
    /// The revoked permit's signature, binding this revocation to that exact permit.
    pub permit_signature: String,
    pub revoked_at: String,
    /// The API key id that revoked it.
    pub revoked_by: String,
    pub reason: String,
}

impl RevocationDocument {
    pub fn from_record(p: &PermitRecord) -> Option<Self> {
        Some(Self {
            format: REVOCATION_FORMAT.into(),
            permit_id: p.id.clone(),
            permit_signature: p.seal.signature.clone().unwrap_or_default(),
            revoked_at: p.seal.revoked_at.clone()?,
            revoked_by: p.seal.revoked_by.clone().unwrap_or_default(),
            reason: p.seal.revocation_reason.clone().unwrap_or_default(),
        })
    }
}

/// JSON with sorted keys and no whitespace.
pub fn canonical_json(v: &Value) -> String {
    fn write(v: &Value, out: &mut String) {
        match v {
            Value::Object(m) => {
                let mut keys: Vec<&String> = m.keys().collect();
                keys.sort();
                out.push('{');
                for (i, k) in keys.into_iter().enumerate() {
                    if i > 0 {
                        out.push(',');
                    }
                    out.push_str(&Value::String(k.clone()).to_string());
                    out.push(':');
                    write(&m[k], out);
                }
                out.push('}');
            }
            Value::Array(a) => {
                out.push('[');
                for (i, x) in a.iter().enumerate() {
                    if i > 0 {
                        out.push(',');
                    }
                    write(x, out);
                }
                out.push(']');
            }
            other => out.push_str(&other.to_string()),
        }
    }
    let mut s = String::new();
    write(v, &mut s);
    s
}

/// Nesting depth a signed document may have (a permit's is 4).
const MAX_DEPTH: usize = 32;

/// Parse a signed document strictly: one JSON value and nothing after it, no object naming a
/// key twice (a lenient parser keeps the last value, so a file with an inserted
/// `"valid_until": "2099-…"` before the real one verifies while a tool reading the first sees
/// 2099), and every number in its canonical form (as [`canonical_json`] prints it, so the
/// bytes read are the bytes signed and no reader can see another value: `20.0`, not `20.00`,
/// `2e1` or `20.0000000000000001`). Whitespace between tokens is allowed.
pub fn parse_strict(text: &str) -> Result<Value, String> {
    let mut p = Strict {
        b: text.as_bytes(),
        i: 0,
    };
    p.ws();
    let v = p.value(0)?;
    p.ws();
    if p.i < p.b.len() {
        return Err(format!(
            "trailing data after the JSON document at byte {}",
            p.i
        ));
    }
    Ok(v)
}

struct Strict<'a> {
    b: &'a [u8],
    i: usize,
}

impl Strict<'_> {
    fn ws(&mut self) {
        while self.i < self.b.len() && matches!(self.b[self.i], b' ' | b'\t' | b'\n' | b'\r') {
            self.i += 1;
        }
    }
    fn err<T>(&self, what: &str) -> Result<T, String> {
        Err(format!("{what} at byte {}", self.i))
    }
    fn eat(&mut self, c: u8) -> bool {
        if self.b.get(self.i) == Some(&c) {
            self.i += 1;
            true
        } else {
            false
        }
    }
    fn value(&mut self, depth: usize) -> Result<Value, String> {
        if depth > MAX_DEPTH {
            return self.err(&format!("nested deeper than {MAX_DEPTH} levels"));
        }
        match self.b.get(self.i) {
            Some(b'{') => self.object(depth),
            Some(b'[') => {
                self.i += 1;
                let mut items = Vec::new();
                self.ws();
                if self.eat(b']') {
                    return Ok(Value::Array(items));
                }
                loop {
                    self.ws();
                    items.push(self.value(depth + 1)?);
                    self.ws();
                    if self.eat(b']') {
                        return Ok(Value::Array(items));
                    }
                    if !self.eat(b',') {
                        return self.err("expected , or ] in an array");
                    }
                }
            }
            Some(b'"') => self.string().map(Value::String),
            Some(b'-' | b'0'..=b'9') => self.number(),
            _ => {
                for (word, v) in [
                    ("true", Value::Bool(true)),
                    ("false", Value::Bool(false)),
                    ("null", Value::Null),
                ] {
                    if self.b[self.i..].starts_with(word.as_bytes()) {
                        self.i += word.len();
                        return Ok(v);
                    }
                }
                self.err("expected a JSON value")
            }
        }
    }
    fn object(&mut self, depth: usize) -> Result<Value, String> {
        self.i += 1;
        let mut m = serde_json::Map::new();
        self.ws();
        if self.eat(b'}') {
            return Ok(Value::Object(m));
        }
        loop {
            self.ws();
            if self.b.get(self.i) != Some(&b'"') {
                return self.err("expected a key in an object");
            }
            let at = self.i;
            let key = self.string()?;
            self.ws();
            if !self.eat(b':') {
                return self.err("expected : after a key");
            }
            self.ws();
            let v = self.value(depth + 1)?;
            if m.insert(key.clone(), v).is_some() {
                return Err(format!(
                    "duplicate key {key:?} at byte {at}: a signed document names each key once"
                ));
            }
            self.ws();
            if self.eat(b'}') {
                return Ok(Value::Object(m));
            }
            if !self.eat(b',') {
                return self.err("expected , or } in an object");
            }
        }
    }
    /// A string token, decoded by serde_json (escapes, control characters).
    fn string(&mut self) -> Result<String, String> {
        let start = self.i;
        self.i += 1;
        while self.i < self.b.len() {
            match self.b[self.i] {
                b'\\' => self.i += 2,
                b'"' => {
                    self.i += 1;
                    let token = std::str::from_utf8(&self.b[start..self.i])
                        .map_err(|_| format!("a string at byte {start} is not UTF-8"))?;
                    return serde_json::from_str(token)
                        .map_err(|e| format!("bad string at byte {start}: {e}"));
                }
                _ => self.i += 1,
            }
        }
        Err(format!("unterminated string at byte {start}"))
    }
    /// A number token (JSON's grammar), refused unless it is its value's canonical form.
    fn number(&mut self) -> Result<Value, String> {
        let start = self.i;
        let digits = |p: &mut Self| {
            let s = p.i;
            while p.i < p.b.len() && p.b[p.i].is_ascii_digit() {
                p.i += 1;
            }
            p.i > s
        };
        self.eat(b'-');
        if !digits(self) {
            return self.err("expected digits in a number");
        }
        if self.eat(b'.') && !digits(self) {
            return self.err("expected digits after a decimal point");
        }
        if (self.eat(b'e') || self.eat(b'E')) && {
            if !self.eat(b'+') {
                self.eat(b'-');
            }
            !digits(self)
        } {
            return self.err("expected digits in an exponent");
        }
        let token = std::str::from_utf8(&self.b[start..self.i]).expect("ASCII digits");
        let v: Value =
            serde_json::from_str(token).map_err(|e| format!("bad number {token}: {e}"))?;
        let canonical = v.to_string();
        if canonical != token {
            return Err(format!(
                "non-canonical number {token} at byte {start} (signed documents write it {canonical})"
            ));
        }
        Ok(v)
    }
}

/// The bytes a signature covers: the domain tag, a newline, the canonical JSON.
pub fn signed_bytes(tag: &str, document: &Value) -> Vec<u8> {
    let mut b = Vec::with_capacity(256);
    b.extend_from_slice(tag.as_bytes());
    b.push(b'\n');
    b.extend_from_slice(canonical_json(document).as_bytes());
    b
}

/// `ed25519:` and the first 8 bytes of SHA-256 of the public key, in hex.
pub fn key_id(public: &VerifyingKey) -> String {
    format!(
        "ed25519:{}",
        crate::permit::short_hash(public.as_bytes(), 8)
    )
}

/// Why a signature does not hold (`document` under domain `tag`, the signature base64).
pub fn verify_value(
    public: &VerifyingKey,
    tag: &str,
    document: &Value,
    signature_b64: Option<&str>,
) -> Result<(), String> {
    let Some(sig) = signature_b64 else {
        return Err("it carries no signature".into());
    };
    let bytes = B64
        .decode(sig.trim())
        .map_err(|_| "its signature is not base64".to_string())?;
    let sig = Signature::from_slice(&bytes)
        .map_err(|_| "its signature is not an Ed25519 signature".to_string())?;
    public
        .verify_strict(&signed_bytes(tag, document), &sig)
        .map_err(|_| {
            "its signature does not match its contents (altered, or not issued by this service's key)"
                .to_string()
        })
}

/// Check a stored permit's signature (and its revocation's, if revoked) with `public`.
pub fn verify_record(public: &VerifyingKey, p: &PermitRecord) -> Result<(), String> {
    verify_record_with(public, public, p)
}

/// [`verify_record`] with the permit's key and the key that signed its revocation.
pub fn verify_record_with(
    permit_key: &VerifyingKey,
    revocation_key: &VerifyingKey,
    p: &PermitRecord,
) -> Result<(), String> {
    let doc = PermitDocument::from_record(p)?;
    let v = serde_json::to_value(&doc).expect("document serialises");
    verify_value(permit_key, PERMIT_FORMAT, &v, p.seal.signature.as_deref())?;
    if let Some(r) = RevocationDocument::from_record(p) {
        let rv = serde_json::to_value(&r).expect("revocation serialises");
        verify_value(
            revocation_key,
            REVOCATION_FORMAT,
            &rv,
            p.seal.revocation_signature.as_deref(),
        )
        .map_err(|e| format!("revocation: {e}"))?;
    }
    Ok(())
}

/// A key a service knows: its public half and whether it was revoked.
#[derive(Debug, Clone)]
pub struct KnownKey {
    pub public: VerifyingKey,
    pub revoked_at: Option<String>,
}

/// The keys a service verifies permits with, by key id: every node's signing key, current or
/// retired (several nodes may each sign with their own; a rotated key keeps verifying what it
/// signed), and the revoked ones, which verify nothing.
#[derive(Debug, Clone, Default)]
pub struct Keyring {
    pub keys: std::collections::HashMap<String, KnownKey>,
}

impl Keyring {
    fn key(&self, id: Option<&str>, what: &str) -> Result<&VerifyingKey, String> {
        let Some(id) = id else {
            return Err(format!("its {what} names no signing key"));
        };
        match self.keys.get(id) {
            None => Err(format!(
                "its {what} was signed with key {id}, which this service does not know"
            )),
            Some(KnownKey {
                revoked_at: Some(at),
                ..
            }) => Err(format!(
                "its {what} was signed with key {id}, which was revoked at {at}"
            )),
            Some(k) => Ok(&k.public),
        }
    }

    /// Check a stored permit (and its revocation) with the keys its rows name.
    pub fn verify(&self, p: &PermitRecord) -> Result<(), String> {
        let permit_key = self.key(p.seal.signing_key_id.as_deref(), "permit")?;
        let revocation_key = match (&p.seal.revoked_at, &p.seal.revocation_key_id) {
            (Some(_), Some(id)) => self.key(Some(id), "revocation")?,
            _ => permit_key,
        };
        verify_record_with(permit_key, revocation_key, p).map_err(|e| {
            format!(
                "{e} (signed with key {})",
                p.seal.signing_key_id.as_deref().unwrap_or("none")
            )
        })
    }
}

/// The service's signing key.
pub struct Signer {
    key: SigningKey,
    id: String,
}

impl std::fmt::Debug for Signer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Signer").field("key_id", &self.id).finish()
    }
}

impl Signer {
    pub fn from_seed(seed: [u8; 32]) -> Self {
        let key = SigningKey::from_bytes(&seed);
        let id = key_id(&key.verifying_key());
        Self { key, id }
    }

    /// A fresh random key (tests, first start).
    pub fn generate() -> Self {
        let mut seed = [0u8; 32];
        getrandom::fill(&mut seed).expect("the operating system's random source works");
        Self::from_seed(seed)
    }

    /// Read the key file, or create it (mode 0600, refusing to overwrite) if it is missing.
    /// A key file readable by group or others is refused.
    pub fn load_or_create(path: &Path) -> Result<(Self, bool), String> {
        match std::fs::read_to_string(path) {
            Ok(text) => {
                #[cfg(unix)]
                {
                    use std::os::unix::fs::PermissionsExt;
                    let mode = std::fs::metadata(path)
                        .map_err(|e| format!("{}: {e}", path.display()))?
                        .permissions()
                        .mode();
                    if mode & 0o077 != 0 {
                        return Err(format!(
                            "signing key file {} is readable by others (mode {:o}); chmod 600 it",
                            path.display(),
                            mode & 0o777
                        ));
                    }
                }
                let line = text
                    .lines()
                    .map(str::trim)
                    .find(|l| !l.is_empty() && !l.starts_with('#'))
                    .unwrap_or("");
                let seed: [u8; 32] = B64
                    .decode(line)
                    .ok()
                    .and_then(|b| b.try_into().ok())
                    .ok_or_else(|| {
                        format!(
                            "signing key file {} does not hold a base64 32-byte Ed25519 seed",
                            path.display()
                        )
                    })?;
                Ok((Self::from_seed(seed), false))
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                let s = Self::generate();
                let mut opts = std::fs::OpenOptions::new();
                opts.write(true).create_new(true);
                #[cfg(unix)]
                {
                    use std::os::unix::fs::OpenOptionsExt;
                    opts.mode(0o600);
                }
                let mut f = opts.open(path).map_err(|e| {
                    format!("cannot create signing key file {}: {e}", path.display())
                })?;
                let text = format!(
                    "# Pontoon permit signing key ({}): Ed25519 seed, base64. Keep it secret and backed up;\n# permits signed with it are refused by a service that has lost it.\n{}\n",
                    s.id,
                    B64.encode(s.key.to_bytes())
                );
                f.write_all(text.as_bytes())
                    .and_then(|_| f.sync_all())
                    .map_err(|e| {
                        format!("cannot write signing key file {}: {e}", path.display())
                    })?;
                Ok((s, true))
            }
            Err(e) => Err(format!(
                "cannot read signing key file {}: {e}",
                path.display()
            )),
        }
    }

    pub fn key_id(&self) -> &str {
        &self.id
    }

    pub fn public(&self) -> VerifyingKey {
        self.key.verifying_key()
    }

    /// The public key, base64 of its 32 bytes.
    pub fn public_b64(&self) -> String {
        B64.encode(self.public().as_bytes())
    }

    /// The raw Ed25519 signature of `document` under domain `tag` (the card document and the
    /// compact forms the offline module signs use it with tags of their own).
    pub fn sign_tagged(&self, tag: &str, document: &Value) -> [u8; 64] {
        self.key.sign(&signed_bytes(tag, document)).to_bytes()
    }

    fn sign_value(&self, tag: &str, v: &Value) -> String {
        B64.encode(self.key.sign(&signed_bytes(tag, v)).to_bytes())
    }

    /// Stamp a new permit: solver version, key id, signature.
    pub fn seal(&self, p: &mut PermitRecord) {
        p.seal.solver_version = Some(SOLVER_VERSION.into());
        p.seal.signing_key_id = Some(self.id.clone());
        let doc = PermitDocument::from_record(p).expect("a new permit's coverage is JSON");
        let v = serde_json::to_value(&doc).expect("document serialises");
        p.seal.signature = Some(self.sign_value(PERMIT_FORMAT, &v));
    }

    /// Sign the revocation of `p` (with `revoked_at`, `revoked_by`, reason already set).
    pub fn sign_revocation(&self, p: &PermitRecord) -> Option<String> {
        let r = RevocationDocument::from_record(p)?;
        let v = serde_json::to_value(&r).expect("revocation serialises");
        Some(self.sign_value(REVOCATION_FORMAT, &v))
    }

    /// Check a stored permit against this key. A permit that names another signing key is
    /// refused with that key's id: the key that could verify it is not this service's (lost
    /// or replaced), which is another fault than an altered row.
    pub fn verify(&self, p: &PermitRecord) -> Result<(), String> {
        if let Some(k) = p.seal.signing_key_id.as_deref()
            && k != self.id
        {
            return Err(format!(
                "it was signed with key {k}, not with this service's signing key {} (the key file was lost or replaced: restore {k}'s key file to honour it)",
                self.id
            ));
        }
        verify_record(&self.public(), p)
    }
}

/// What `GET /v1/permits/{id}/document` returns and `pontoon permits verify` reads.
pub fn export(p: &PermitRecord) -> Result<Value, String> {
    let doc = PermitDocument::from_record(p)?;
    let revocation = RevocationDocument::from_record(p).map(|r| {
        serde_json::json!({
            "document": r,
            "signature": p.seal.revocation_signature,
            "key_id": p.seal.revocation_key_id.as_ref().or(p.seal.signing_key_id.as_ref()),
        })
    });
    Ok(serde_json::json!({
        "format": PERMIT_FORMAT,
        "algorithm": ALGORITHM,
        "key_id": p.seal.signing_key_id,
        "document": doc,
        "signature": p.seal.signature,
        "revocation": revocation,
    }))
}

/// The public keys a text gives, by key id: the JSON body of `GET /v1/permit-signing-key`
/// (its `keys`, every key still valid, then its own `key_id` / `public_key`, last), or one bare
/// base64 key (`None` for its id: it stands for any).
pub fn parse_public_keys(text: &str) -> Result<Vec<(Option<String>, VerifyingKey)>, String> {
    let Ok(v) = serde_json::from_str::<Value>(text.trim()) else {
        return Ok(vec![(None, parse_public_key(text)?)]);
    };
    let mut out = Vec::new();
    let entries = v
        .get("keys")
        .and_then(Value::as_array)
        .cloned()
        .unwrap_or_default();
    for e in entries.iter().chain(std::iter::once(&v)) {
        if let (Some(id), Some(b64)) = (
            e.get("key_id").and_then(Value::as_str),
            e.get("public_key").and_then(Value::as_str),
        ) {
            out.push((Some(id.to_string()), parse_public_key(b64)?));
        }
    }
    if out.is_empty() {
        return Err("the JSON has no \"key_id\" and \"public_key\"".into());
    }
    Ok(out)
}

/// A public key from text: base64 of the 32 raw bytes, or the JSON body of
/// `GET /v1/permit-signing-key`.
pub fn parse_public_key(text: &str) -> Result<VerifyingKey, String> {
    let text = text.trim();
    let b64 = match serde_json::from_str::<Value>(text) {
        Ok(v) => v
            .get("public_key")
            .and_then(Value::as_str)
            .ok_or("the JSON has no \"public_key\" string")?
            .to_string(),
        Err(_) => text.to_string(),
    };
    let bytes: [u8; 32] = B64
        .decode(b64.trim())
        .ok()
        .and_then(|b| b.try_into().ok())
        .ok_or("not a base64 32-byte Ed25519 public key")?;
    VerifyingKey::from_bytes(&bytes).map_err(|_| "not a valid Ed25519 public key".to_string())
}

/// What an offline verification found.
#[derive(Debug, Clone, PartialEq)]
pub struct Verified {
    pub document: PermitDocument,
    /// The signed revocation, if the export carries one.
    pub revoked: Option<RevocationDocument>,
}

/// The signature algorithm an export names.
pub const ALGORITHM: &str = "Ed25519";

/// Check that `v` is an object with only the fields `allowed`.
pub fn only_fields(v: &Value, what: &str, allowed: &[&str]) -> Result<(), String> {
    let m = v
        .as_object()
        .ok_or_else(|| format!("{what} is not a JSON object"))?;
    match m.keys().find(|k| !allowed.contains(&k.as_str())) {
        Some(k) => Err(format!(
            "{what} has an unknown field {k:?} (it has {})",
            allowed.join(", ")
        )),
        None => Ok(()),
    }
}

/// Verify an exported permit (the JSON of [`export`], read with [`parse_strict`]) with
/// `public`. Fails on any changed, added or removed field of the document, on a revocation
/// that does not verify, and on an envelope that is not what [`export`] writes: an unknown
/// field, a `format` other than [`PERMIT_FORMAT`], an `algorithm` other than Ed25519, or a
/// `key_id` that is not `public`'s (the envelope is not signed, so it must agree with what
/// is).
pub fn verify_export(public: &VerifyingKey, exported: &Value) -> Result<Verified, String> {
    verify_export_with(&|_| Some(*public), exported)
}

/// [`verify_export`] with the key each signature names (`key_id` of the export, and of its
/// revocation), looked up by `key` (several nodes may each sign with their own key).
pub fn verify_export_with(
    key: &dyn Fn(Option<&str>) -> Option<VerifyingKey>,
    exported: &Value,
) -> Result<Verified, String> {
    only_fields(
        exported,
        "the file",
        &[
            "format",
            "algorithm",
            "key_id",
            "document",
            "signature",
            "revocation",
        ],
    )?;
    match exported.get("format").and_then(Value::as_str) {
        Some(PERMIT_FORMAT) => {}
        other => {
            return Err(format!(
                "unknown format {other:?} (expected {PERMIT_FORMAT:?})"
            ));
        }
    }
    match exported.get("algorithm").and_then(Value::as_str) {
        Some(ALGORITHM) => {}
        other => {
            return Err(format!(
                "unknown signature algorithm {other:?} (expected {ALGORITHM:?})"
            ));
        }
    }
    let named = |v: &Value, what: &str| {
        let id = v.get("key_id").and_then(Value::as_str);
        key(id).ok_or_else(|| {
            format!(
                "no public key given for the {what}'s key {}",
                id.unwrap_or("(none named)")
            )
        })
    };
    let public = &named(exported, "permit")?;
    let ours = key_id(public);
    match exported.get("key_id").and_then(Value::as_str) {
        Some(k) if k == ours => {}
        other => {
            return Err(format!(
                "key_id {other:?} is not the id of the key given ({ours}): verify with the key that signed it"
            ));
        }
    }
    let doc_value = exported
        .get("document")
        .ok_or("the file has no \"document\"")?;
    let document: PermitDocument = serde_json::from_value(doc_value.clone())
        .map_err(|e| format!("the document is not a permit document: {e}"))?;
    if document.format != PERMIT_FORMAT {
        return Err(format!(
            "unknown permit format {:?} (expected {PERMIT_FORMAT})",
            document.format
        ));
    }
    verify_value(
        public,
        PERMIT_FORMAT,
        doc_value,
        exported.get("signature").and_then(Value::as_str),
    )
    .map_err(|e| format!("permit {}: {e}", document.permit_id))?;
    let revoked = match exported.get("revocation") {
        None | Some(Value::Null) => None,
        Some(r) => {
            only_fields(r, "the revocation", &["document", "signature", "key_id"])?;
            let rv = r.get("document").ok_or("revocation without a document")?;
            let rd: RevocationDocument = serde_json::from_value(rv.clone())
                .map_err(|e| format!("the revocation is malformed: {e}"))?;
            // The revoking node's key (a permit's own key may be another node's).
            let revocation_key = match r.get("key_id") {
                Some(Value::String(_)) => named(r, "revocation")?,
                _ => *public,
            };
            if let Some(Value::String(k)) = r.get("key_id")
                && *k != key_id(&revocation_key)
            {
                return Err(format!(
                    "the revocation's key_id {k:?} is not the id of the key given for it"
                ));
            }
            verify_value(
                &revocation_key,
                REVOCATION_FORMAT,
                rv,
                r.get("signature").and_then(Value::as_str),
            )
            .map_err(|e| format!("revocation: {e}"))?;
            if rd.permit_id != document.permit_id
                || Some(rd.permit_signature.as_str())
                    != exported.get("signature").and_then(Value::as_str)
            {
                return Err("the revocation belongs to another permit".into());
            }
            Some(rd)
        }
    };
    Ok(Verified { document, revoked })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::store::{PermitRecord, PermitSeal};

    fn permit() -> PermitRecord {
        PermitRecord {
            id: "pmt-1".into(),
            assessment_id: "a-1".into(),
            bridge_key: "ribbon-84-hinged-steel".into(),
            vehicle_id: "veh-1".into(),
            vehicle_label: "truck 40.0 t".into(),
            vehicle_class: None,
            min_speed_kmh: 5.0,
            max_speed_kmh: 20.0,
            spacing_m: 30.5,
            max_vehicles: 1,
            min_eccentricity_m: -0.5,
            max_eccentricity_m: 0.5,
            min_current_ms: 0.0,
            max_current_ms: 0.0,
            freeboard_utilisation: 0.6,
            freeboard_limit: 0.8,
            coverage_json: r#"{"min_speed_kmh":5.0,"max_speed_kmh":20.0,"bridge_hash":"ab"}"#
                .into(),
            issued_at: "2026-01-01T00:00:00.000000Z".into(),
            valid_until: "2026-01-04T00:00:00.000000Z".into(),
            seal: PermitSeal::default(),
        }
    }

    #[test]
    fn canonical_form_sorts_keys_at_every_level() {
        let v: Value =
            serde_json::from_str(r#"{"b":1,"a":{"d":[1,{"z":0,"y":2.5}],"c":"x"}}"#).unwrap();
        assert_eq!(
            canonical_json(&v),
            r#"{"a":{"c":"x","d":[1,{"y":2.5,"z":0}]},"b":1}"#
        );
    }

    /// RFC 8032 §7.1, TEST 1: the empty message under the all-`9d61…` seed. Checks that the
    /// crate is used as Ed25519 (not a variant) from an outside vector.
    #[test]
    fn rfc8032_test_vector() {
        let seed: [u8; 32] =
            hex("9d61b19deffd5a60ba844af492ec2cc44449c5697b326919703bac031cae7f60")
                .try_into()
                .unwrap();
        let s = Signer::from_seed(seed);
        assert_eq!(
            s.public().as_bytes().to_vec(),
            hex("d75a980182b10ab7d54bfed3c964073a0ee172f3daa62325af021a68f707511a")
        );
        let sig = s.key.sign(b"");
        assert_eq!(
            sig.to_bytes().to_vec(),
            hex(
                "e5564300c360ac729086e2cc806e828a84877f1eb8e5d974d873e065224901555fb8821590a33bacc61e39701cf9b46bd25bf5f0595bbe24655141438e7a100b"
            )
        );
    }

    fn hex(s: &str) -> Vec<u8> {
        (0..s.len())
            .step_by(2)
            .map(|i| u8::from_str_radix(&s[i..i + 2], 16).unwrap())
            .collect()
    }

    #[test]
    fn every_promised_column_is_signed() {
        let s = Signer::generate();
        let mut p = permit();
        s.seal(&mut p);
        assert_eq!(s.verify(&p), Ok(()));
        type Edit = fn(&mut PermitRecord);
        let edits: [(&str, Edit); 12] = [
            ("max_speed_kmh", |p| p.max_speed_kmh = 25.0),
            ("min_speed_kmh", |p| p.min_speed_kmh = 1.0),
            ("valid_until", |p| {
                p.valid_until = "2027-01-01T00:00:00.000000Z".into()
            }),
            ("bridge_key", |p| p.bridge_key = "other".into()),
            ("vehicle_id", |p| p.vehicle_id = "veh-2".into()),
            ("vehicle_class", |p| p.vehicle_class = Some("MLC70T".into())),
            ("max_eccentricity_m", |p| p.max_eccentricity_m = 1.0),
            ("max_current_ms", |p| p.max_current_ms = 1.0),
            ("max_vehicles", |p| p.max_vehicles = 5),
            ("coverage_json", |p| {
                p.coverage_json = p.coverage_json.replace("20.0", "30.0")
            }),
            ("assessment_id", |p| p.assessment_id = "a-2".into()),
            ("solver_version", |p| {
                p.seal.solver_version = Some("9.9.9".into())
            }),
        ];
        for (name, edit) in edits {
            let mut q = p.clone();
            edit(&mut q);
            assert!(
                s.verify(&q).is_err(),
                "changing {name} must break the signature"
            );
        }
        // Another service's key does not verify it, and an unsigned row is refused.
        assert!(Signer::generate().verify(&p).is_err());
        let mut unsigned = permit();
        unsigned.seal.solver_version = Some(SOLVER_VERSION.into());
        assert!(s.verify(&unsigned).unwrap_err().contains("no signature"));
    }

    #[test]
    fn exported_permits_verify_offline_and_revocations_bind() {
        let s = Signer::generate();
        let mut p = permit();
        s.seal(&mut p);
        let e = export(&p).unwrap();
        let ok = verify_export(&s.public(), &e).unwrap();
        assert_eq!(ok.revoked, None);
        let mut changed = e.clone();
        changed["document"]["speed_kmh"]["max"] = serde_json::json!(20.5);
        assert!(verify_export(&s.public(), &changed).is_err());
        let mut added = e.clone();
        added["document"]["note"] = serde_json::json!("x");
        assert!(verify_export(&s.public(), &added).is_err());

        p.seal.revoked_at = Some("2026-01-02T00:00:00.000000Z".into());
        p.seal.revoked_by = Some("key-1".into());
        p.seal.revocation_reason = Some("bridge damaged".into());
        p.seal.revocation_signature = s.sign_revocation(&p);
        assert_eq!(s.verify(&p), Ok(()));
        let r = verify_export(&s.public(), &export(&p).unwrap()).unwrap();
        assert_eq!(r.revoked.unwrap().reason, "bridge damaged");
        let mut unrevoked_by_hand = p.clone();
        unrevoked_by_hand.seal.revocation_reason = Some("typo".into());
        assert!(s.verify(&unrevoked_by_hand).is_err());
    }

    /// Strict reading (issue 27, item 2): what serde_json accepts and a signed document may
    /// not contain. The canonical forms are serde_json's own printing (the signed bytes).
    #[test]
    fn signed_documents_are_read_strictly() {
        let ok =
            r#" {"a": [1, 2.5, -0.125, 1e+300, 1e-7, "x\u0041"], "b": {"c": null, "d": true}} "#;
        assert_eq!(
            parse_strict(ok).unwrap(),
            serde_json::from_str::<Value>(ok).unwrap()
        );
        for (bad, why) in [
            (r#"{"a": 1, "a": 2}"#, "duplicate key \"a\""),
            (r#"{"a": {"b": 1, "\u0062": 2}}"#, "duplicate key \"b\""),
            (r#"{"a": 1} {"a": 2}"#, "trailing data"),
            (r#"{"a": 1}x"#, "trailing data"),
            (r#"{"a": 20.00}"#, "non-canonical number 20.00"),
            (r#"{"a": 2e1}"#, "non-canonical number 2e1"),
            (r#"{"a": 1E+300}"#, "non-canonical number 1E+300"),
            (r#"{"a": 1e300}"#, "non-canonical number 1e300"),
            (r#"{"a": -0}"#, "non-canonical number -0"),
            (
                r#"{"a": 0.1000000000000000055511151231257827}"#,
                "non-canonical",
            ),
            (r#"{"a": 01}"#, "bad number 01"),
            (r#"{"a": 1,}"#, "expected a key"),
            (r#"{"a" 1}"#, "expected :"),
            (r#"{"a": "unterminated}"#, "unterminated string"),
            (r#"[1 2]"#, "expected , or ]"),
            ("", "expected a JSON value"),
        ] {
            let e = parse_strict(bad).unwrap_err();
            assert!(e.contains(why), "{bad}: {e}");
        }
        let deep = format!("{}1{}", "[".repeat(40), "]".repeat(40));
        assert!(parse_strict(&deep).unwrap_err().contains("nested deeper"));
    }

    /// The envelope (issue 27, item 3): format, algorithm and key id must be what the signed
    /// content and the key given say, and no field may be added.
    #[test]
    fn the_export_envelope_is_checked() {
        let s = Signer::generate();
        let mut p = permit();
        s.seal(&mut p);
        let e = export(&p).unwrap();
        assert!(verify_export(&s.public(), &e).is_ok());
        for (field, value) in [
            ("algorithm", Value::from("none")),
            ("format", Value::from("pontoon-permit/0")),
            ("key_id", Value::from(Signer::generate().key_id())),
            ("extra", Value::from(1)),
        ] {
            let mut x = e.clone();
            x[field] = value;
            assert!(verify_export(&s.public(), &x).is_err(), "{field}");
        }
        let mut x = e.clone();
        x.as_object_mut().unwrap().remove("algorithm");
        assert!(verify_export(&s.public(), &x).is_err());
        // A permit that names another key is refused with that key's id.
        let other = Signer::generate();
        let why = other.verify(&p).unwrap_err();
        assert!(
            why.contains(s.key_id()) && why.contains(other.key_id()),
            "{why}"
        );
    }

    #[test]
    fn key_file_is_created_private_and_read_back() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("k");
        let (a, created) = Signer::load_or_create(&path).unwrap();
        assert!(created);
        let (b, created) = Signer::load_or_create(&path).unwrap();
        assert!(!created);
        assert_eq!(a.public(), b.public());
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let mode = std::fs::metadata(&path).unwrap().permissions().mode();
            assert_eq!(mode & 0o777, 0o600);
            std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o644)).unwrap();
            assert!(Signer::load_or_create(&path).is_err());
        }
    }
}
