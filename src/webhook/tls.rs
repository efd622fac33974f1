//! The TLS client of `https://` deliveries: rustls (the `ring` provider, TLS 1.2 and 1.3),
//! trusting the Mozilla root programme's roots (`webpki-roots`, built in, so a minimal image
//! without a system store still verifies) and any roots of `PONTOON_WEBHOOK_CA_FILE` (a private
//! CA). The receiver's certificate must chain to one of them and name the URL's host (a DNS
//! name or an IP address); there is no switch to turn verification off.

use std::sync::Arc;

use tokio_rustls::rustls::pki_types::{CertificateDer, ServerName};
use tokio_rustls::rustls::{ClientConfig, RootCertStore};

/// The client configuration every attempt shares: the built-in roots plus `extra`.
pub fn client_config(extra: Vec<CertificateDer<'static>>) -> Result<Arc<ClientConfig>, String> {
    let mut roots = RootCertStore {
        roots: webpki_roots::TLS_SERVER_ROOTS.to_vec(),
    };
    for (n, c) in extra.into_iter().enumerate() {
        roots
            .add(c)
            .map_err(|e| format!("PONTOON_WEBHOOK_CA_FILE: certificate {}: {e}", n + 1))?;
    }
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
        assert!(client_config(Vec::new()).is_ok());
        assert!(webpki_roots::TLS_SERVER_ROOTS.len() > 100);
        let junk = CertificateDer::from(vec![0x30, 0x03, 0x02, 0x01, 0x00]);
        assert!(
            client_config(vec![junk])
                .unwrap_err()
                .contains("certificate 1")
        );
    }
}
