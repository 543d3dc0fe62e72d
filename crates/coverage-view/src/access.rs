//! Who may use the view: which `Host` it answers, which pages may open its
//! WebSocket, and who may edit. Pure functions of the request's headers,
//! so that every rule has a unit test.
//!
//! - **Host.** Every request must name the view by an IP literal (no DNS
//!   name can be rebound to it) or `localhost`, or by the host of an
//!   allowed origin. Anything else gets 403, which stops DNS-rebinding
//!   pages. The port is not checked: behind a published container port or
//!   a forward, the browser's port is not the one the view listens on.
//! - **Origin.** A browser page opening `/ws` sends its origin; it must be
//!   the view's own (`http://` + the request's host) or one of the allowed
//!   origins (`--view-origin`), else 403: a foreign page the operator
//!   happens to open cannot reach the swarm (cross-site WebSocket
//!   hijacking). A client that sends no origin is not a page, and may open
//!   the WebSocket only with the token (the server's guard checks it).
//! - **Token.** Only a connection that presents the run's operator token
//!   (`/ws?token=...`, compared in constant time) may edit; any other is
//!   read-only and told so.

/// Shortest and longest operator token accepted.
pub const TOKEN_LEN: (usize, usize) = (16, 256);

/// Who may use the view.
#[derive(Debug, Clone, Default)]
pub struct Access {
    /// The operator's token; `None`: nobody may edit.
    pub token: Option<String>,
    /// Origins besides the view's own whose pages may connect, as
    /// `scheme://host[:port]`.
    pub origins: Vec<String>,
}

impl Access {
    /// Edits with `token` (checked with [`check_token`]).
    pub fn with_token(token: String) -> Self {
        Self {
            token: Some(token),
            origins: Vec::new(),
        }
    }
}

/// A fresh random operator token: 128 bits from the OS, in hex.
///
/// # Errors
/// The OS gave no randomness.
pub fn generate_token() -> Result<String, String> {
    let mut bytes = [0u8; 16];
    getrandom::getrandom(&mut bytes)
        .map_err(|e| format!("no randomness for the view token: {e}"))?;
    Ok(bytes.iter().map(|b| format!("{b:02x}")).collect())
}

/// A token given by the operator (`--view-token`, `COVERAGE_VIEW_TOKEN`)
/// must be URL-safe and long enough not to be guessed.
///
/// # Errors
/// What is wrong with it, without echoing it.
pub fn check_token(token: &str) -> Result<(), String> {
    let n = token.len();
    if n < TOKEN_LEN.0 || n > TOKEN_LEN.1 {
        return Err(format!(
            "the view token has {n} characters: it needs {} to {}",
            TOKEN_LEN.0, TOKEN_LEN.1
        ));
    }
    let safe = |c: char| c.is_ascii_alphanumeric() || "-_.~".contains(c);
    if !token.chars().all(safe) {
        return Err("the view token may hold only letters, digits and - _ . ~".into());
    }
    Ok(())
}

/// `--view-token`, as a command-line parser: see [`check_token`].
///
/// # Errors
/// What is wrong with the token.
pub fn parse_token(s: &str) -> Result<String, String> {
    check_token(s).map(|()| s.to_owned())
}

/// `--view-origin`, as a command-line parser: `http://HOST[:PORT]` or
/// `https://HOST[:PORT]`, nothing after.
///
/// # Errors
/// What was expected.
pub fn parse_origin(s: &str) -> Result<String, String> {
    let ok = s.split_once("://").is_some_and(|(scheme, rest)| {
        matches!(scheme, "http" | "https")
            && !rest.is_empty()
            && !rest.contains(['/', '?', '#', ' ', '@'])
    });
    if ok {
        Ok(s.to_owned())
    } else {
        Err(format!(
            "expected http://HOST[:PORT] or https://HOST[:PORT], got {s:?}"
        ))
    }
}

/// Whether `given` is the token, in time that depends only on the lengths.
pub fn same_token(given: &str, token: &str) -> bool {
    let (a, b) = (given.as_bytes(), token.as_bytes());
    let mut diff = a.len() ^ b.len();
    for (i, y) in b.iter().enumerate() {
        let x = a.get(i).copied().unwrap_or(0);
        diff |= usize::from(x ^ y);
    }
    diff == 0
}

/// Splits `host[:port]` (IPv6 in brackets) into the name and the port
/// (80 if none).
fn split_host(host: &str) -> Option<(&str, u16)> {
    let (name, port) = if let Some(rest) = host.strip_prefix('[') {
        let end = rest.find(']')?;
        let port = rest[end + 1..].strip_prefix(':');
        (&rest[..end], port)
    } else {
        match host.rsplit_once(':') {
            Some((n, p)) => (n, Some(p)),
            None => (host, None),
        }
    };
    let port = match port {
        Some(p) => p.parse().ok()?,
        None => 80,
    };
    (!name.is_empty()).then_some((name, port))
}

/// The `host[:port]` of an origin `scheme://host[:port]`.
fn origin_host(origin: &str) -> Option<&str> {
    let (_, rest) = origin.split_once("://")?;
    Some(rest.trim_end_matches('/'))
}

impl Access {
    /// Whether a request with this `Host` header is for the view.
    pub fn host_allowed(&self, host: Option<&str>) -> bool {
        let Some(host) = host.map(str::trim) else {
            return false;
        };
        if self
            .origins
            .iter()
            .filter_map(|o| origin_host(o))
            .any(|h| h.eq_ignore_ascii_case(host))
        {
            return true;
        }
        let Some((name, _)) = split_host(host) else {
            return false;
        };
        name.parse::<std::net::IpAddr>().is_ok() || name.eq_ignore_ascii_case("localhost")
    }

    /// Whether a WebSocket handshake from `origin` may go on, for a request
    /// whose (allowed) `Host` is `host`.
    pub fn origin_allowed(&self, origin: Option<&str>, host: &str) -> bool {
        let Some(origin) = origin.map(|o| o.trim().trim_end_matches('/')) else {
            return true; // not a browser page
        };
        let own = format!("http://{}", host.trim());
        origin.eq_ignore_ascii_case(&own)
            || self
                .origins
                .iter()
                .any(|o| o.trim_end_matches('/').eq_ignore_ascii_case(origin))
    }

    /// Whether a connection that presented `given` may edit.
    pub fn may_edit(&self, given: Option<&str>) -> bool {
        match (&self.token, given) {
            (Some(t), Some(g)) => same_token(g, t),
            _ => false,
        }
    }
}

/// The value of `key` in the query of `path` (`/ws?token=...`).
pub fn query_value<'a>(path: &'a str, key: &str) -> Option<&'a str> {
    let (_, query) = path.split_once('?')?;
    query
        .split('&')
        .filter_map(|kv| kv.split_once('='))
        .find(|(k, _)| *k == key)
        .map(|(_, v)| v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_host_must_be_an_ip_or_localhost() {
        let a = Access::default();
        assert!(a.host_allowed(Some("127.0.0.1:8080")));
        assert!(a.host_allowed(Some("localhost:8080")));
        assert!(a.host_allowed(Some("[::1]:8080")));
        assert!(a.host_allowed(Some("10.1.2.3")));
        // A published container port: the browser's port is not the view's.
        assert!(a.host_allowed(Some("127.0.0.1:49152")));
        // DNS rebinding: a name that resolves here now.
        assert!(!a.host_allowed(Some("evil.example:8080")));
        assert!(!a.host_allowed(Some("127.0.0.1.evil.example")));
        assert!(!a.host_allowed(None));
        assert!(!a.host_allowed(Some("")));
        assert!(!a.host_allowed(Some("[::1")));
        assert!(!a.host_allowed(Some("127.0.0.1:notaport")));
        // A name the operator allowed.
        let b = Access {
            origins: vec!["http://swarm.lab:8080".into()],
            ..Access::default()
        };
        assert!(b.host_allowed(Some("swarm.lab:8080")));
        assert!(!b.host_allowed(Some("other.lab:8080")));
    }

    #[test]
    fn only_the_views_own_pages_or_allowed_origins_open_the_socket() {
        let a = Access {
            origins: vec!["https://ops.example".into()],
            ..Access::default()
        };
        let host = "127.0.0.1:8080";
        assert!(a.origin_allowed(Some("http://127.0.0.1:8080"), host));
        assert!(a.origin_allowed(Some("https://ops.example/"), host));
        assert!(a.origin_allowed(None, host));
        assert!(!a.origin_allowed(Some("http://evil.example"), host));
        assert!(!a.origin_allowed(Some("http://localhost:8080"), host));
        assert!(!a.origin_allowed(Some("null"), host));
        assert!(!a.origin_allowed(Some("http://127.0.0.1:8081"), host));
    }

    #[test]
    fn only_the_token_edits() {
        let t = generate_token().unwrap();
        assert_eq!(t.len(), 32);
        assert_ne!(t, generate_token().unwrap());
        check_token(&t).unwrap();
        let a = Access::with_token(t.clone());
        assert!(a.may_edit(Some(&t)));
        assert!(!a.may_edit(None));
        assert!(!a.may_edit(Some("")));
        assert!(!a.may_edit(Some(&t[..31])));
        assert!(!a.may_edit(Some(&format!("{t}0"))));
        assert!(!Access::default().may_edit(Some(&t)));
        assert!(same_token("abc", "abc") && !same_token("abd", "abc"));
    }

    #[test]
    fn a_given_token_must_be_long_and_url_safe() {
        assert!(check_token("short").unwrap_err().contains("5 characters"));
        assert!(check_token("has spaces in it, sixteen+").is_err());
        assert!(check_token(&"x".repeat(300)).is_err());
        check_token("operator-token_2026.lab~").unwrap();
    }

    #[test]
    fn origins_are_a_scheme_and_a_host() {
        parse_origin("http://swarm.lab:8080").unwrap();
        parse_origin("https://ops.example").unwrap();
        for bad in [
            "swarm.lab:8080",
            "ftp://x",
            "http://",
            "http://x/path",
            "http://u@x",
        ] {
            assert!(parse_origin(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn the_token_is_read_from_the_query() {
        assert_eq!(query_value("/ws?token=abc&x=1", "token"), Some("abc"));
        assert_eq!(query_value("/ws?x=1&token=abc", "token"), Some("abc"));
        assert_eq!(query_value("/ws", "token"), None);
        assert_eq!(query_value("/ws?tokenx=abc", "token"), None);
    }
}
