//! The configuration as an experiment's JSON files hold it (`config.json`
//! and `summary.json`'s `config`).
//!
//! serde_json writes both an unset optional setting and a non-finite
//! number as `null`. So a directory run with `planner.max_tip_depth_m =
//! inf` (no depth limit) and one run with it unset (then: the grid's
//! depth) had the same `config.json`, and the resume check took one's
//! trials for the other's. The record goes through TOML's data model instead, as
//! `slag config` and `--config` do: an unset setting is absent, and a
//! non-finite number is the string `"inf"`, `"-inf"` or `"nan"` (no string
//! setting takes those values).

use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::trial::TrialConfig;

/// `config` as its JSON record.
pub fn to_record(config: &TrialConfig) -> Result<serde_json::Value, toml::ser::Error> {
    Ok(toml_to_json(toml::Value::try_from(config)?))
}

/// The configuration a JSON record holds (a `null`, as files written by
/// earlier versions hold for an unset setting, is read as unset).
pub fn from_record(record: serde_json::Value) -> Result<TrialConfig, toml::de::Error> {
    let value = json_to_toml(record).unwrap_or_else(|| toml::Value::Table(toml::Table::new()));
    TrialConfig::deserialize(value)
}

/// `record` with every `null` left out (of its object or array), as
/// [`from_record`] reads it.
pub fn without_nulls(record: serde_json::Value) -> serde_json::Value {
    json_to_toml(record).map_or(serde_json::Value::Null, toml_to_json)
}

fn toml_to_json(value: toml::Value) -> serde_json::Value {
    use serde_json::Value;
    match value {
        toml::Value::String(s) => Value::String(s),
        toml::Value::Integer(i) => Value::from(i),
        toml::Value::Float(f) => serde_json::Number::from_f64(f)
            .map(Value::Number)
            .unwrap_or_else(|| Value::String(non_finite_name(f).to_owned())),
        toml::Value::Boolean(b) => Value::Bool(b),
        toml::Value::Datetime(d) => Value::String(d.to_string()),
        toml::Value::Array(items) => Value::Array(items.into_iter().map(toml_to_json).collect()),
        toml::Value::Table(table) => Value::Object(
            table
                .into_iter()
                .map(|(k, v)| (k, toml_to_json(v)))
                .collect(),
        ),
    }
}

fn non_finite_name(f: f64) -> &'static str {
    if f.is_nan() {
        "nan"
    } else if f > 0.0 {
        "inf"
    } else {
        "-inf"
    }
}

/// `None` for a `null` (left out of its table or array).
fn json_to_toml(value: serde_json::Value) -> Option<toml::Value> {
    use serde_json::Value;
    Some(match value {
        Value::Null => return None,
        Value::Bool(b) => toml::Value::Boolean(b),
        Value::Number(n) => match n.as_i64() {
            Some(i) => toml::Value::Integer(i),
            None => toml::Value::Float(n.as_f64().unwrap_or(f64::NAN)),
        },
        Value::String(s) => match s.as_str() {
            "inf" => toml::Value::Float(f64::INFINITY),
            "-inf" => toml::Value::Float(f64::NEG_INFINITY),
            "nan" => toml::Value::Float(f64::NAN),
            _ => toml::Value::String(s),
        },
        Value::Array(items) => {
            toml::Value::Array(items.into_iter().filter_map(json_to_toml).collect())
        }
        Value::Object(map) => toml::Value::Table(
            map.into_iter()
                .filter_map(|(k, v)| json_to_toml(v).map(|v| (k, v)))
                .collect(),
        ),
    })
}

/// `#[serde(with = "config_record")]` for a [`TrialConfig`] field of a JSON
/// file.
pub(crate) fn serialize<S: Serializer>(config: &TrialConfig, s: S) -> Result<S::Ok, S::Error> {
    to_record(config)
        .map_err(serde::ser::Error::custom)?
        .serialize(s)
}

/// The other half of [`serialize`].
pub(crate) fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<TrialConfig, D::Error> {
    from_record(serde_json::Value::deserialize(d)?).map_err(serde::de::Error::custom)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn with_depth(depth: f64) -> TrialConfig {
        let mut config = TrialConfig::default();
        config.planner.max_tip_depth_m = depth;
        config
    }

    fn with_max_range(range: Option<f64>) -> TrialConfig {
        let mut config = TrialConfig::default();
        config.scenario.filter.beam.max_range_m = range;
        config
    }

    #[test]
    fn unset_and_infinite_settings_have_different_records_that_read_back() {
        let unset = to_record(&with_max_range(None)).unwrap();
        let inf = to_record(&with_max_range(Some(f64::INFINITY))).unwrap();
        assert_ne!(unset, inf);
        let beam = |r: &serde_json::Value| r["scenario"]["filter"]["beam"].clone();
        assert!(beam(&unset).get("max_range_m").is_none());
        assert_eq!(beam(&inf)["max_range_m"], "inf");
        assert_eq!(from_record(unset).unwrap(), with_max_range(None));
        assert_eq!(
            from_record(inf).unwrap(),
            with_max_range(Some(f64::INFINITY))
        );
        let no_limit = with_depth(f64::INFINITY);
        let record = to_record(&no_limit).unwrap();
        assert_eq!(record["planner"]["max_tip_depth_m"], "inf");
        assert_eq!(from_record(record).unwrap(), no_limit);
        let finite = with_depth(0.05);
        assert_eq!(from_record(to_record(&finite).unwrap()).unwrap(), finite);
    }

    #[test]
    fn a_summary_keeps_an_infinite_setting() {
        let summary = crate::experiment::ExperimentSummary {
            config: with_depth(f64::INFINITY),
            contingencies: Default::default(),
            paper_claims: Vec::new(),
        };
        let text = serde_json::to_string(&summary).unwrap();
        assert!(text.contains(r#""max_tip_depth_m":"inf""#), "{text}");
        let back: crate::experiment::ExperimentSummary = serde_json::from_str(&text).unwrap();
        assert_eq!(back, summary);
    }

    #[test]
    fn an_earlier_versions_null_reads_as_unset() {
        let mut record = to_record(&TrialConfig::default()).unwrap();
        record["scenario"]["filter"]["beam"]["max_range_m"] = serde_json::Value::Null;
        assert_eq!(from_record(record).unwrap(), TrialConfig::default());
    }
}
