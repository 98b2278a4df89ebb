//! A self-signed certificate for the tests of TLS, included by path by
//! the tests that need one (here and in `sim-server`'s command tests).

/// A self-signed certificate for localhost and its key, both PEM, marked a
/// CA (`ca`) or a leaf.
pub(crate) fn certificate(ca: bool) -> (Vec<u8>, Vec<u8>) {
    let mut params = rcgen::CertificateParams::new(vec!["localhost".to_string()]).unwrap();
    params.is_ca = if ca {
        rcgen::IsCa::Ca(rcgen::BasicConstraints::Unconstrained)
    } else {
        rcgen::IsCa::ExplicitNoCa
    };
    let key = rcgen::KeyPair::generate().unwrap();
    let cert = params.self_signed(&key).unwrap();
    (cert.pem().into_bytes(), key.serialize_pem().into_bytes())
}
