//! The file forms of a fault and of its link: flat tables checked against the fault kinds,
//! so that `kind = "dropout"`, `p = 0.3` and `{ from = 1, to = 2 }` are what users write.

use fmi2_model::hint::did_you_mean;
use serde::{Deserialize, Serialize};

use super::schema::{half, tau, DropoutMode, FaultKind, FaultSpec, LinkRef};

/// The kinds as written in files, with the parameter each takes.
const KINDS: [(&str, &str); 6] = [
    ("sin_rand", "amplitude, tau"),
    ("loss", "no parameter"),
    ("scale", "factor"),
    ("dropout", "p, tau, mode"),
    ("delay", "d"),
    ("noise", "sigma, tau"),
];

/// The file form of [`FaultSpec`]: one flat table whose parameters depend on `kind`, so that
/// users write `kind = "dropout"`, `p = 0.3` rather than a nested tagged table.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct FaultRepr {
    link: LinkRef,
    start: f64,
    end: f64,
    // The paper's faults are written in the order they always were: link, start, end,
    // amplitude, tau, kind.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    amplitude: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    tau: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    kind: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    factor: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    p: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    mode: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    d: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    sigma: Option<f64>,
}

impl TryFrom<FaultRepr> for FaultSpec {
    type Error = String;

    fn try_from(r: FaultRepr) -> Result<Self, String> {
        let what = format!("the fault on the {}", r.link);
        let kind_name = r.kind.as_deref().unwrap_or("sin_rand");
        let known = KINDS.iter().find(|(k, _)| *k == kind_name).map(|(k, _)| *k);
        let Some(kind_name) = known else {
            let hint = did_you_mean(kind_name, KINDS.iter().map(|(k, _)| *k))
                .map(|k| format!("did you mean kind = \"{k}\"? "))
                .unwrap_or_default();
            let all: Vec<String> = KINDS.iter().map(|(k, p)| format!("{k} ({p})")).collect();
            return Err(format!(
                "{what}: unknown kind = \"{kind_name}\"; {hint}the kinds are {}",
                all.join(", ")
            ));
        };
        // Every parameter given must belong to the kind: a `p` on a `scale` is a typo or a
        // forgotten `kind`, never something to ignore silently.
        let given: [(&str, bool); 7] = [
            ("amplitude", r.amplitude.is_some()),
            ("tau", r.tau.is_some()),
            ("factor", r.factor.is_some()),
            ("p", r.p.is_some()),
            ("mode", r.mode.is_some()),
            ("d", r.d.is_some()),
            ("sigma", r.sigma.is_some()),
        ];
        let takes: &[&str] = match kind_name {
            "sin_rand" => &["amplitude", "tau"],
            "loss" => &[],
            "scale" => &["factor"],
            "dropout" => &["p", "tau", "mode"],
            "delay" => &["d"],
            _ => &["sigma", "tau"],
        };
        for (field, present) in given {
            if present && !takes.contains(&field) {
                let owners: Vec<String> = KINDS
                    .iter()
                    .filter(|(_, p)| p.split(", ").any(|x| x == field))
                    .map(|(k, _)| format!("\"{k}\""))
                    .collect();
                let owners = owners.join(" or ");
                let takes = if takes.is_empty() {
                    "no parameter".to_string()
                } else {
                    takes.join(", ")
                };
                let fix = if r.kind.is_none() {
                    format!("add kind = {owners} if that is the fault meant, or remove {field}")
                } else {
                    format!("remove {field} (a parameter of kind = {owners})")
                };
                return Err(format!(
                    "{what}: {field} does not apply to kind = \"{kind_name}\", which takes {takes}; {fix}"
                ));
            }
        }
        let need = |v: Option<f64>, field: &str, meaning: &str, example: &str| {
            v.ok_or_else(|| {
                format!(
                    "{what}: kind = \"{kind_name}\" needs {field} ({meaning}); add e.g. {field} = {example}"
                )
            })
        };
        let kind = match kind_name {
            "sin_rand" => FaultKind::SinRand,
            "loss" => FaultKind::Loss,
            "scale" => FaultKind::Scale {
                factor: need(
                    r.factor,
                    "factor",
                    "the weight becomes factor times the nominal one",
                    "0.5",
                )?,
            },
            "dropout" => {
                let p = need(
                    r.p,
                    "p",
                    "the probability of losing the link in each period tau, in [0, 1]",
                    "0.2",
                )?;
                let mode = match r.mode.as_deref() {
                    None | Some("zero") => DropoutMode::Zero,
                    Some("hold") => DropoutMode::Hold,
                    Some(other) => {
                        let hint = did_you_mean(other, ["zero", "hold"])
                            .map(|m| format!("did you mean mode = \"{m}\"? "))
                            .unwrap_or_default();
                        return Err(format!(
                            "{what}: unknown mode = \"{other}\"; {hint}a dropout's mode is \"zero\" \
                             (weight 0 while lost, the default) or \"hold\" (the receiver keeps the \
                             last value it got)"
                        ));
                    }
                };
                FaultKind::Dropout { p, mode }
            }
            "delay" => FaultKind::Delay {
                d: need(r.d, "d", "how many seconds late the values arrive", "0.05")?,
            },
            _ => FaultKind::Noise {
                sigma: need(
                    r.sigma,
                    "sigma",
                    "the standard deviation of the added noise",
                    "0.01",
                )?,
            },
        };
        Ok(FaultSpec {
            link: r.link,
            start: r.start,
            end: r.end,
            amplitude: r.amplitude.unwrap_or_else(half),
            tau: r.tau.unwrap_or_else(tau),
            kind,
        })
    }
}

impl From<FaultSpec> for FaultRepr {
    fn from(f: FaultSpec) -> Self {
        let mut r = FaultRepr {
            link: f.link,
            start: f.start,
            end: f.end,
            amplitude: None,
            tau: None,
            kind: Some(f.kind.name().to_string()),
            factor: None,
            p: None,
            mode: None,
            d: None,
            sigma: None,
        };
        match f.kind {
            FaultKind::SinRand => {
                r.amplitude = Some(f.amplitude);
                r.tau = Some(f.tau);
            }
            FaultKind::Loss => {}
            FaultKind::Scale { factor } => r.factor = Some(factor),
            FaultKind::Dropout { p, mode } => {
                r.tau = Some(f.tau);
                r.p = Some(p);
                r.mode = Some(mode.name().to_string());
            }
            FaultKind::Delay { d } => r.d = Some(d),
            FaultKind::Noise { sigma } => {
                r.tau = Some(f.tau);
                r.sigma = Some(sigma);
            }
        }
        r
    }
}

/// The file form of [`LinkRef`]: a flat table, so that users type
/// `{ from = 1, to = 2 }` or `{ pin = 5 }` rather than a tagged enum.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct LinkRepr {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    from: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    to: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pin: Option<usize>,
}

impl TryFrom<LinkRepr> for LinkRef {
    type Error = String;

    fn try_from(r: LinkRepr) -> Result<Self, String> {
        match (r.from, r.to, r.pin) {
            (Some(from), Some(to), None) => Ok(LinkRef::Edge { from, to }),
            (None, None, Some(agent)) => Ok(LinkRef::Pin { agent }),
            _ => Err(
                "`link` must be either { from = j, to = i } (the edge j -> i, a_ij) \
                 or { pin = i } (the leader pin of agent i, b_i)"
                    .to_string(),
            ),
        }
    }
}

impl From<LinkRef> for LinkRepr {
    fn from(l: LinkRef) -> Self {
        match l {
            LinkRef::Edge { from, to } => LinkRepr {
                from: Some(from),
                to: Some(to),
                pin: None,
            },
            LinkRef::Pin { agent } => LinkRepr {
                pin: Some(agent),
                ..LinkRepr::default()
            },
        }
    }
}
