//! Certificates for the TLS tests, made with the `openssl` command: a CA,
//! a gateway certificate for 127.0.0.1, and client certificates whose
//! common names are the users of the access-control roles. In a directory
//! of the test's own, removed on drop.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use crate::unique_instance;

pub struct Certificates {
    pub dir: PathBuf,
}

fn openssl(dir: &Path, args: &[&str]) {
    let output = Command::new("openssl")
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .output()
        .expect("run openssl");
    assert!(
        output.status.success(),
        "openssl {}: {}",
        args.join(" "),
        String::from_utf8_lossy(&output.stderr)
    );
}

impl Certificates {
    /// None, said on stderr, where `openssl` is not installed.
    pub fn make(tag: &str) -> Option<Certificates> {
        if Command::new("openssl").arg("version").output().is_err() {
            eprintln!("skipped: openssl is not installed (apt-get install openssl)");
            return None;
        }
        let dir = std::env::temp_dir().join(unique_instance(tag));
        std::fs::create_dir_all(&dir).expect("certificate directory");
        let certificates = Certificates { dir };
        certificates.authority("ca");
        certificates.sign("ca", "gateway", "serverAuth");
        Some(certificates)
    }

    /// `openssl req` with a new P-256 key into `key`, and `rest`.
    fn request_with_new_key(&self, key: &str, rest: &[&str]) {
        let mut args = vec![
            "req",
            "-newkey",
            "ec",
            "-pkeyopt",
            "ec_paramgen_curve:prime256v1",
            "-nodes",
            "-keyout",
            key,
        ];
        args.extend_from_slice(rest);
        openssl(&self.dir, &args);
    }

    /// A CA of its own (`NAME.pem`, `NAME-key.pem`).
    pub fn authority(&self, name: &str) {
        let (key, cert) = (format!("{name}-key.pem"), format!("{name}.pem"));
        let subject = format!("/CN=usm test {name}");
        self.request_with_new_key(
            &key,
            &[
                "-x509",
                "-out",
                &cert,
                "-days",
                "2",
                "-subj",
                &subject,
                "-addext",
                "basicConstraints=critical,CA:TRUE",
                "-addext",
                "keyUsage=critical,keyCertSign,cRLSign",
            ],
        );
    }

    /// A certificate for `name` (its common name) that `ca` signed, for
    /// 127.0.0.1 and localhost; `usage` is serverAuth or clientAuth.
    pub fn sign(&self, ca: &str, name: &str, usage: &str) {
        let (key, request, cert) = (
            format!("{name}-key.pem"),
            format!("{name}.csr"),
            format!("{name}.pem"),
        );
        let subject = format!("/CN={name}");
        self.request_with_new_key(&key, &["-out", &request, "-subj", &subject]);
        let extensions = self.dir.join(format!("{name}.ext"));
        std::fs::write(
            &extensions,
            format!(
                "basicConstraints=CA:FALSE\nkeyUsage=critical,digitalSignature\n\
                 extendedKeyUsage={usage}\nsubjectAltName=IP:127.0.0.1,DNS:localhost\n"
            ),
        )
        .expect("extensions file");
        openssl(
            &self.dir,
            &[
                "x509",
                "-req",
                "-in",
                &request,
                "-CA",
                &format!("{ca}.pem"),
                "-CAkey",
                &format!("{ca}-key.pem"),
                "-CAcreateserial",
                "-out",
                &cert,
                "-days",
                "2",
                "-extfile",
                &format!("{name}.ext"),
            ],
        );
    }

    pub fn path(&self, file: &str) -> String {
        self.dir.join(file).display().to_string()
    }

    /// A client's zenoh configuration: `ca` to check the gateway, and the
    /// certificate of `user` (None: none shown).
    pub fn client_config(&self, ca: &str, user: Option<&str>) -> String {
        let shown = user.map_or(String::new(), |user| {
            format!(
                r#"connect_certificate: "{}", connect_private_key: "{}", enable_mtls: true,"#,
                self.path(&format!("{user}.pem")),
                self.path(&format!("{user}-key.pem"))
            )
        });
        let text = format!(
            r#"{{ transport: {{ link: {{ tls: {{ root_ca_certificate: "{}", {shown} }} }} }} }}"#,
            self.path(&format!("{ca}.pem"))
        );
        let file = self
            .dir
            .join(format!("client-{}.json5", user.unwrap_or("none")));
        std::fs::write(&file, text).expect("client config");
        file.display().to_string()
    }
}

impl Drop for Certificates {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}
