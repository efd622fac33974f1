//! The TLS client of `https://` deliveries: rustls (the `ring` provider, TLS 1.2 and 1.3),
//! trusting the Mozilla root programme's roots (`webpki-roots`, built in, so a minimal image
//! without a system store still verifies) and any roots of `PONTOON_WEBHOOK_CA_FILE` (a private
//! CA). The receiver's certificate must chain to one of them and name the URL's host (a DNS
//! name or an IP address); there is no switch to turn verification off.

use std::sync::Arc;

use tokio_rustls::rustls::pki_types::ServerName;
use tokio_rustls::rustls::{ClientConfig, RootCertStore};

/// The client configuration every attempt shares, trusting `roots`
/// (`WebhookConfig::trust_roots`: the built-in ones and `PONTOON_WEBHOOK_CA_FILE`'s).
pub fn client_config(roots: RootCertStore) -> Result<Arc<ClientConfig>, String> {
    // The ring provider rather than aws-lc-rs (no C toolchain beyond ring's, a shorter build);
    // rustls marks it deprecated because it offers no post-quantum key exchange, which a
    // signed notice of a state change does not need.
    #[expect(deprecated)]
    let provider = Arc::new(tokio_rustls::rustls::crypto::ring::default_provider());
    let mut cfg = ClientConfig::builder_with_provider(provider)
        .with_safe_default_protocol_versions()
        .map_err(|e| format!("TLS: {e}"))?
        .with_root_certificates(roots)
        .with_no_client_auth();
    cfg.alpn_protocols = vec![b"http/1.1".to_vec()];
    Ok(Arc::new(cfg))
}

/// The name the receiver's certificate must carry: the URL's host, a DNS name or an address.
pub fn server_name(host: &str) -> Result<ServerName<'static>, String> {
    ServerName::try_from(host.to_string())
        .map_err(|e| format!("{host:?} is no TLS server name: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_dns_names_or_addresses() {
        assert!(matches!(
            server_name("hooks.example").unwrap(),
            ServerName::DnsName(_)
        ));
        assert!(matches!(
            server_name("127.0.0.1").unwrap(),
            ServerName::IpAddress(_)
        ));
        assert!(matches!(
            server_name("::1").unwrap(),
            ServerName::IpAddress(_)
        ));
        assert!(server_name("bad name").is_err());
    }

    #[test]
    fn the_built_in_roots_are_there() {
        let roots = crate::config::WebhookConfig::default()
            .trust_roots()
            .unwrap();
        assert!(roots.len() > 100);
        assert!(client_config(roots).is_ok());
    }
}
