//! Where a run's router listens: a Unix socket in the run folder, or a
//! free loopback port for TCP (and UDP).

use std::path::{Path, PathBuf};

use crate::ProcessError;

/// How `swarm run`'s processes reach the router on this host.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Transport {
    /// A Unix socket (`router.sock` in the run folder).
    Unix,
    /// TCP on loopback, on a free port.
    Tcp,
    /// TCP and UDP on loopback, on a port free for both.
    Udp,
}

impl Transport {
    /// What the run's children say with `--transport`.
    pub(super) fn zenoh(self) -> coverage_cli::Transport {
        match self {
            Transport::Udp => coverage_cli::Transport::Udp,
            Transport::Unix | Transport::Tcp => coverage_cli::Transport::Tcp,
        }
    }
}

/// Longest Unix socket path `swarm run` uses (Linux allows 107 bytes).
const MAX_SOCKET_PATH: usize = 100;

/// Where the run's router listens and its clients connect, and the socket
/// file to remove afterwards (Unix sockets): `router.sock` in the run
/// folder, else in the temporary folder when the run folder's path is too
/// long or holds what an endpoint cannot (`?`, `#`, not UTF-8), else TCP.
pub(super) fn router_endpoint(
    transport: Transport,
    dir: &Path,
    tag: &str,
) -> Result<(String, Option<PathBuf>), ProcessError> {
    if transport == Transport::Unix {
        let in_dir = std::path::absolute(dir.join("router.sock")).ok();
        let in_tmp = std::env::temp_dir().join(format!("coverage-{tag}.sock"));
        let usable = |p: &PathBuf| {
            p.to_str()
                .filter(|s| s.len() <= MAX_SOCKET_PATH && !s.contains(['?', '#']))
                .map(str::to_owned)
        };
        for socket in in_dir.into_iter().chain([in_tmp]) {
            if let Some(text) = usable(&socket) {
                return Ok((format!("unixsock-stream/{text}"), Some(socket)));
            }
        }
    }
    let port = match transport {
        Transport::Udp => free_port_pair()?,
        Transport::Unix | Transport::Tcp => free_port()?,
    };
    Ok((format!("tcp/127.0.0.1:{port}"), None))
}

/// A port on 127.0.0.1 free for TCP and for UDP.
///
/// # Errors
/// [`ProcessError`] (failure) if none was found in a few tries.
pub fn free_port_pair() -> Result<u16, ProcessError> {
    for _ in 0..64 {
        let port = free_port()?;
        if std::net::UdpSocket::bind(("127.0.0.1", port)).is_ok() {
            return Ok(port);
        }
    }
    Err(ProcessError::failure(
        "cannot find a port on 127.0.0.1 free for both TCP and UDP",
    ))
}

/// Removes the router's socket and Zenoh's lock file beside it when
/// dropped, however the run ends (a killed world leaves them).
pub(super) struct RemoveOnDrop(pub(super) PathBuf);

impl Drop for RemoveOnDrop {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
        let mut lock = self.0.clone().into_os_string();
        lock.push(".lock");
        let _ = std::fs::remove_file(lock);
    }
}

/// A free TCP port on loopback (bound, read, released).
pub fn free_port() -> Result<u16, ProcessError> {
    std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .map_err(|e| {
            ProcessError::failure(format!("cannot find a free TCP port on 127.0.0.1: {e}"))
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_router_socket_is_in_the_run_folder_when_its_path_fits() {
        let dir = std::env::temp_dir().join("run-a");
        let (endpoint, socket) = router_endpoint(Transport::Unix, &dir, "t1").unwrap();
        assert_eq!(socket.as_deref(), Some(dir.join("router.sock").as_path()));
        assert_eq!(
            endpoint,
            format!("unixsock-stream/{}", dir.join("router.sock").display())
        );
    }

    #[test]
    fn a_run_folder_an_endpoint_cannot_name_puts_the_socket_in_the_temporary_folder() {
        let long = std::env::temp_dir().join("x".repeat(MAX_SOCKET_PATH));
        let odd = std::env::temp_dir().join("run#1");
        for dir in [long, odd] {
            let (endpoint, socket) = router_endpoint(Transport::Unix, &dir, "t2").unwrap();
            let expected = std::env::temp_dir().join("coverage-t2.sock");
            assert_eq!(
                socket.as_deref(),
                Some(expected.as_path()),
                "{}",
                dir.display()
            );
            assert!(endpoint.starts_with("unixsock-stream/"), "{endpoint}");
        }
    }

    #[test]
    fn tcp_listens_on_a_free_loopback_port() {
        let (endpoint, socket) =
            router_endpoint(Transport::Tcp, Path::new("anywhere"), "t3").unwrap();
        assert!(socket.is_none());
        let port: u16 = endpoint
            .strip_prefix("tcp/127.0.0.1:")
            .and_then(|p| p.parse().ok())
            .unwrap_or_else(|| panic!("{endpoint}"));
        assert!(port > 0);
    }
}
