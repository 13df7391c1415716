//! The hosts file of a cluster: one `host:port` per process, in process order.

use crate::error::{Error, Result};
use std::net::ToSocketAddrs;
use std::path::Path;

/// Reads a hosts file: one `host:port` a line, in process order; blank lines and `#`
/// comments are skipped. Each entry must resolve, so a typo fails here, naming its line,
/// rather than as a peer that never connects.
pub fn read_hosts(path: &Path) -> Result<Vec<String>> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::HostsIo {
        path: path.to_owned(),
        source,
    })?;
    let mut hosts = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let bad = |message: String| Error::Hosts {
            path: path.to_owned(),
            line: i + 1,
            message,
        };
        let Some((host, port)) = line.rsplit_once(':') else {
            return Err(bad(format!("{line:?} is not host:port")));
        };
        if host.is_empty() || port.parse::<u16>().is_err() {
            return Err(bad(format!("{line:?} is not host:port (port 1-65535)")));
        }
        match line.to_socket_addrs() {
            Ok(a) if a.len() > 0 => {}
            Ok(_) => return Err(bad(format!("{host:?} resolves to no address"))),
            Err(e) => return Err(bad(format!("{host:?} does not resolve: {e}"))),
        }
        if hosts.iter().any(|h| h == line) {
            return Err(bad(format!("{line:?} is listed twice")));
        }
        hosts.push(line.to_owned());
    }
    if hosts.is_empty() {
        return Err(Error::Hosts {
            path: path.to_owned(),
            line: 0,
            message: "no host:port lines".into(),
        });
    }
    Ok(hosts)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hosts_files_are_read_and_bad_lines_named() {
        let dir = std::env::temp_dir().join(format!("hosts-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let good = dir.join("good");
        std::fs::write(
            &good,
            "# two processes\n127.0.0.1:2101\n\n127.0.0.1:2102 # second\n",
        )
        .unwrap();
        assert_eq!(
            read_hosts(&good).unwrap(),
            vec!["127.0.0.1:2101".to_string(), "127.0.0.1:2102".to_string()]
        );
        let bad = dir.join("bad");
        std::fs::write(&bad, "127.0.0.1:2101\n127.0.0.1\n").unwrap();
        let e = read_hosts(&bad).unwrap_err().to_string();
        assert!(e.ends_with("bad:2: \"127.0.0.1\" is not host:port"), "{e}");
        std::fs::write(&bad, "127.0.0.1:99999\n").unwrap();
        let e = read_hosts(&bad).unwrap_err().to_string();
        assert!(e.contains("bad:1:"), "{e}");
        let e = read_hosts(&dir.join("missing")).unwrap_err();
        assert!(matches!(e, Error::HostsIo { .. }), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
