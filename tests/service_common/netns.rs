//! Hosts made of network namespaces for a test (`ip netns add`), joined by veth pairs with a
//! /30 subnet each, and removed when the [`Net`] is dropped. Needs root.

use std::process::Command;

/// Why namespaces cannot be made here, if they cannot.
pub fn unavailable() -> Option<String> {
    let uid = Command::new("id").arg("-u").output().ok()?;
    if String::from_utf8_lossy(&uid.stdout).trim() != "0" {
        return Some("network namespaces need root (id -u is not 0)".into());
    }
    let probe = format!("p29probe{}", std::process::id());
    let made = Command::new("ip").args(["netns", "add", &probe]).output();
    match made {
        Ok(o) if o.status.success() => {
            let _ = Command::new("ip").args(["netns", "del", &probe]).status();
            None
        }
        Ok(o) => Some(format!(
            "ip netns add failed: {}",
            String::from_utf8_lossy(&o.stderr).trim()
        )),
        Err(e) => Some(format!("cannot run ip: {e}")),
    }
}

fn ip(args: &[&str]) {
    let out = Command::new("ip").args(args).output().unwrap();
    assert!(
        out.status.success(),
        "ip {}: {}",
        args.join(" "),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The namespaces and links of one test.
pub struct Net {
    /// Names start with it (unique per process).
    tag: String,
    /// The second octet of every address (10.x.link.1|2).
    octet: u8,
    namespaces: Vec<String>,
    /// Root-side interfaces (deleting a namespace deletes the rest).
    root_links: Vec<String>,
    links: u8,
}

/// One end of a link.
#[derive(Debug, Clone)]
pub struct End {
    /// `None`: the root namespace (where the test runs).
    pub ns: Option<String>,
    pub ifname: String,
    pub ip: String,
}

impl Net {
    pub fn new() -> Net {
        let pid = std::process::id();
        Net {
            tag: format!("p29{}", pid % 100_000),
            octet: 100 + (pid % 150) as u8,
            namespaces: Vec::new(),
            root_links: Vec::new(),
            links: 0,
        }
    }

    /// A new namespace (its loopback up); its full name.
    pub fn host(&mut self, name: &str) -> String {
        let ns = format!("{}{name}", self.tag);
        ip(&["netns", "add", &ns]);
        self.namespaces.push(ns.clone());
        ip(&["-n", &ns, "link", "set", "lo", "up"]);
        ns
    }

    /// A veth pair between `a` (`None`: the root namespace) and `b`, addresses
    /// 10.x.k.1/30 and 10.x.k.2/30.
    pub fn link(&mut self, a: Option<&str>, b: &str) -> (End, End) {
        self.links += 1;
        let k = self.links;
        let (ia, ib) = (format!("{}a{k}", self.tag), format!("{}b{k}", self.tag));
        ip(&["link", "add", &ia, "type", "veth", "peer", "name", &ib]);
        ip(&["link", "set", &ib, "netns", b]);
        match a {
            Some(ns) => ip(&["link", "set", &ia, "netns", ns]),
            None => self.root_links.push(ia.clone()),
        }
        let ends = [
            (
                a.map(str::to_string),
                ia,
                format!("10.{}.{k}.1", self.octet),
            ),
            (Some(b.to_string()), ib, format!("10.{}.{k}.2", self.octet)),
        ];
        let [ea, eb] = ends.map(|(ns, ifname, addr)| {
            let mut args: Vec<&str> = Vec::new();
            if let Some(n) = &ns {
                args.extend(["-n", n]);
            }
            let cidr = format!("{addr}/30");
            let mut add = args.clone();
            add.extend(["addr", "add", &cidr, "dev", &ifname]);
            ip(&add);
            let mut up = args.clone();
            up.extend(["link", "set", &ifname, "up"]);
            ip(&up);
            End {
                ns,
                ifname,
                ip: addr,
            }
        });
        (ea, eb)
    }

    /// Cut (`false`) or restore (`true`) a link at one of its ends.
    pub fn set(&self, end: &End, up: bool) {
        let state = if up { "up" } else { "down" };
        match &end.ns {
            Some(ns) => ip(&["-n", ns, "link", "set", &end.ifname, state]),
            None => ip(&["link", "set", &end.ifname, state]),
        }
    }

    /// The `ip netns exec` prefix of namespace `ns`.
    pub fn exec(ns: &str) -> Vec<String> {
        ["ip", "netns", "exec", ns].map(String::from).to_vec()
    }
}

impl Default for Net {
    fn default() -> Self {
        Net::new()
    }
}

impl Drop for Net {
    fn drop(&mut self) {
        for l in &self.root_links {
            let _ = Command::new("ip").args(["link", "del", l]).status();
        }
        for ns in &self.namespaces {
            let _ = Command::new("ip").args(["netns", "del", ns]).status();
        }
    }
}
