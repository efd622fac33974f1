//! Signing as the Standard Webhooks specification has it (standardwebhooks.com): a secret
//! `whsec_` + base64 of random bytes; each attempt's headers `webhook-id` (the delivery's id,
//! the same on every retry), `webhook-timestamp` (the attempt's time, Unix seconds) and
//! `webhook-signature` = `v1,` + base64(HMAC-SHA256(the secret's bytes,
//! "{id}.{timestamp}.{body}")), so a receiver's existing verifier library accepts it and
//! refuses a replay outside its tolerance or an altered body.

use base64::Engine;
use hmac::{Hmac, KeyInit, Mac};
use sha2::Sha256;

const B64: base64::engine::GeneralPurpose = base64::engine::general_purpose::STANDARD;

/// The secret's prefix.
pub const PREFIX: &str = "whsec_";

/// Random bytes of a new secret (the specification asks for 24 to 64).
pub const SECRET_BYTES: usize = 32;

/// A new secret: `whsec_` + base64 of [`SECRET_BYTES`] bytes from the operating system.
pub fn new_secret() -> String {
    let mut key = [0u8; SECRET_BYTES];
    getrandom::fill(&mut key).expect("the operating system's random source works");
    format!("{PREFIX}{}", B64.encode(key))
}

/// The key bytes of a secret (`None` if it is not `whsec_` + base64).
pub fn key_of(secret: &str) -> Option<Vec<u8>> {
    B64.decode(secret.strip_prefix(PREFIX)?).ok()
}

/// The `webhook-signature` header value for one attempt.
pub fn signature(secret: &str, id: &str, timestamp_s: i64, body: &str) -> Option<String> {
    let key = key_of(secret)?;
    let mut mac = Hmac::<Sha256>::new_from_slice(&key).ok()?;
    mac.update(format!("{id}.{timestamp_s}.{body}").as_bytes());
    Some(format!("v1,{}", B64.encode(mac.finalize().into_bytes())))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The specification's own example (the Standard Webhooks repository's test vector:
    /// secret, id, timestamp and payload as published there, with its signature).
    #[test]
    fn the_specifications_example_signs_alike() {
        let secret = "whsec_MfKQ9r8GKYqrTwjUPD8ILPZIo2LaLaSw";
        let id = "msg_p5jXN8AQM9LWM0D4loKWxJek";
        let body = r#"{"test": 2432232314}"#;
        assert_eq!(
            signature(secret, id, 1614265330, body).unwrap(),
            "v1,g0hM9SsE+OTPJTGt/tmIKtSyZlE3uFJELVlNIOLJ1OE="
        );
    }

    #[test]
    fn secrets_are_fresh_and_long_enough() {
        let (a, b) = (new_secret(), new_secret());
        assert_ne!(a, b);
        assert_eq!(key_of(&a).unwrap().len(), SECRET_BYTES);
        assert!(key_of("nope").is_none());
    }
}
