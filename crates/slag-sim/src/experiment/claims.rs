//! The paper's claims about its experiment (docs/spec/SCENARIO.md, "The paper's
//! result"), checked against an experiment's trials: what a user
//! reproducing the paper reads first.
//!
//! The paper ran 12 trials per contingency and reports:
//! * every trial, easy and hard, ended with less than 2 cm of error;
//! * easy trials localised "generally in under 100 filter updates" (taken
//!   here as the median trial);
//! * hard trials took "generally 100–200 filter updates" (the median, in
//!   `[100, 200]`), and pushing was what made them succeed (taken here as:
//!   every successful hard trial pushed; that forbidding pushes makes them
//!   fail more often needs a second run, `--no-push`).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::summary::ContingencySummary;
use crate::trial::TrialSummary;

/// One of the paper's claims and whether an experiment bears it out.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PaperClaim {
    /// The claim, in words.
    pub claim: String,
    /// Whether this experiment's trials bear it out; `None` when it ran no
    /// trial the claim speaks of.
    pub holds: Option<bool>,
    /// The numbers behind the verdict.
    pub detail: String,
}

impl PaperClaim {
    /// `✓`, `✗` or `–` (not tested), then the claim and its numbers: a
    /// line of `slag experiment`'s output and of `summary.md`.
    pub fn line(&self) -> String {
        let mark = match self.holds {
            Some(true) => "✓",
            Some(false) => "✗",
            None => "–",
        };
        format!("{mark} {}: {}", self.claim, self.detail)
    }
}

/// The paper's claims, checked against `contingencies` (by name, `"easy"`
/// and `"hard"`, as in [`super::ExperimentSummary`]), run with the planner
/// allowed to push or not (`planner.model.pushing`): without, the claim
/// that pushing makes hard trials succeed is not tested (the trials'
/// contacts with the occluder are bumps, not planned pushes).
pub fn paper_claims(
    contingencies: &BTreeMap<String, ContingencySummary>,
    pushing: bool,
) -> Vec<PaperClaim> {
    let trials = |name: &str| -> &[TrialSummary] {
        contingencies
            .get(name)
            .map_or(&[][..], |c| c.trials.as_slice())
    };
    let (easy, hard) = (trials("easy"), trials("hard"));
    vec![
        below_2_cm("every easy trial ends within 2 cm", easy),
        below_2_cm("every hard trial ends within 2 cm", hard),
        median_updates(
            "easy trials localise in under 100 filter updates (median)",
            contingencies.get("easy"),
            |m| m < 100.0,
        ),
        median_updates(
            "hard trials take 100–200 filter updates (median)",
            contingencies.get("hard"),
            |m| (100.0..=200.0).contains(&m),
        ),
        if pushing {
            successes_pushed(hard)
        } else {
            PaperClaim {
                claim: PUSHING_CLAIM.into(),
                holds: None,
                detail: "pushing disabled (planner.model.pushing = false): compare with a run that pushes".into(),
            }
        },
    ]
}

/// The claim that pushing is what makes hard trials succeed.
const PUSHING_CLAIM: &str = "hard trials succeed by pushing (every successful one pushed)";

fn not_tested(claim: &str) -> PaperClaim {
    PaperClaim {
        claim: claim.into(),
        holds: None,
        detail: "no such trials in this experiment".into(),
    }
}

/// `ok` of `of`, then `suffix`, then the exceptions (`; not seed 2 (13.36
/// cm), …`); the claim holds when there are none.
fn tally(claim: &str, ok: usize, of: usize, suffix: &str, exceptions: &[String]) -> PaperClaim {
    let mut detail = format!("{ok} of {of}{suffix}");
    if !exceptions.is_empty() {
        detail.push_str(&format!("; not {}", exceptions.join(", ")));
    }
    PaperClaim {
        claim: claim.into(),
        holds: Some(exceptions.is_empty()),
        detail,
    }
}

fn below_2_cm(claim: &str, trials: &[TrialSummary]) -> PaperClaim {
    if trials.is_empty() {
        return not_tested(claim);
    }
    let failed: Vec<String> = trials
        .iter()
        .filter(|t| !t.success)
        .map(|t| format!("seed {} ({:.2} cm)", t.seed, 100.0 * t.final_error_m))
        .collect();
    tally(
        claim,
        trials.len() - failed.len(),
        trials.len(),
        "",
        &failed,
    )
}

fn median_updates(
    claim: &str,
    summary: Option<&ContingencySummary>,
    holds: impl Fn(f64) -> bool,
) -> PaperClaim {
    match summary.filter(|c| !c.trials.is_empty()) {
        None => not_tested(claim),
        Some(c) => PaperClaim {
            claim: claim.into(),
            holds: Some(holds(c.median_filter_updates)),
            detail: format!(
                "median {} over {} trials",
                c.median_filter_updates,
                c.trials.len()
            ),
        },
    }
}

fn successes_pushed(hard: &[TrialSummary]) -> PaperClaim {
    let claim = PUSHING_CLAIM;
    if hard.is_empty() {
        return not_tested(claim);
    }
    let successes: Vec<&TrialSummary> = hard.iter().filter(|t| t.success).collect();
    if successes.is_empty() {
        return PaperClaim {
            claim: claim.into(),
            holds: Some(false),
            detail: "no hard trial succeeded".into(),
        };
    }
    let unpushed: Vec<String> = successes
        .iter()
        .filter(|t| t.pushes == 0)
        .map(|t| format!("seed {}", t.seed))
        .collect();
    tally(
        claim,
        successes.len() - unpushed.len(),
        successes.len(),
        " successes pushed",
        &unpushed,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contingency::Contingency;
    use crate::trial::WallTime;
    use slag_core::planner::Termination;

    fn trial(
        contingency: Contingency,
        seed: u64,
        error_cm: f64,
        updates: usize,
        pushes: usize,
    ) -> TrialSummary {
        TrialSummary {
            contingency,
            seed,
            final_error_m: error_cm / 100.0,
            success: error_cm < 2.0,
            filter_updates: updates,
            replans: 0,
            pushes,
            target_moved_m: 0.0,
            target_turned_rad: 0.0,
            relocalisations: 0,
            termination: Termination::GoalReached,
            goal_probability: 0.9,
            wall: WallTime::default(),
        }
    }

    fn experiment(
        easy: Vec<TrialSummary>,
        hard: Vec<TrialSummary>,
    ) -> BTreeMap<String, ContingencySummary> {
        let mut by = BTreeMap::new();
        for (name, trials) in [("easy", easy), ("hard", hard)] {
            if !trials.is_empty() {
                by.insert(name.to_string(), ContingencySummary::new(trials));
            }
        }
        by
    }

    /// The paper's outcome holds every claim; the README's 12 + 12 (two
    /// hard failures, one hard success without a push, a hard median of
    /// 246 updates) fails three, each naming its trials.
    #[test]
    fn claims_hold_for_the_papers_outcome_and_name_what_fails() {
        use Contingency::{Easy, Hard};
        let paper = experiment(
            (0..12)
                .map(|s| trial(Easy, s, 0.5, 80 + s as usize, 0))
                .collect(),
            (0..12).map(|s| trial(Hard, s, 1.0, 150, 1)).collect(),
        );
        let claims = paper_claims(&paper, true);
        assert_eq!(claims.len(), 5);
        assert!(claims.iter().all(|c| c.holds == Some(true)), "{claims:#?}");
        assert_eq!(claims[0].detail, "12 of 12");
        assert_eq!(claims[2].detail, "median 85.5 over 12 trials");

        let mut hard: Vec<_> = (0..12).map(|s| trial(Hard, s, 1.0, 246, 2)).collect();
        hard[2] = trial(Hard, 2, 13.36, 401, 1);
        hard[8] = trial(Hard, 8, 9.28, 156, 1);
        hard[10] = trial(Hard, 10, 0.7, 221, 0);
        let ours = experiment((0..12).map(|s| trial(Easy, s, 0.5, 96, 0)).collect(), hard);
        let claims = paper_claims(&ours, true);
        let holds: Vec<_> = claims.iter().map(|c| c.holds).collect();
        assert_eq!(
            holds,
            [
                Some(true),
                Some(false),
                Some(true),
                Some(false),
                Some(false)
            ]
        );
        assert_eq!(
            claims[1].detail,
            "10 of 12; not seed 2 (13.36 cm), seed 8 (9.28 cm)"
        );
        assert_eq!(claims[4].detail, "9 of 10 successes pushed; not seed 10");
        assert!(claims[1].line().starts_with("✗ every hard trial"));
    }

    /// The median bounds are strict below 100 for easy, inclusive 100–200
    /// for hard; a contingency that did not run is not tested.
    #[test]
    fn boundaries_and_missing_contingencies() {
        use Contingency::{Easy, Hard};
        let at = |easy_updates: usize, hard_updates: usize| {
            paper_claims(
                &experiment(
                    vec![trial(Easy, 0, 0.5, easy_updates, 0)],
                    vec![trial(Hard, 0, 0.5, hard_updates, 1)],
                ),
                true,
            )
        };
        assert_eq!(at(99, 100)[2].holds, Some(true));
        assert_eq!(at(100, 200)[2].holds, Some(false));
        assert_eq!(at(99, 200)[3].holds, Some(true));
        assert_eq!(at(99, 99)[3].holds, Some(false));
        assert_eq!(at(99, 201)[3].holds, Some(false));

        let easy_only = paper_claims(&experiment(vec![trial(Easy, 0, 0.5, 90, 0)], vec![]), true);
        let holds: Vec<_> = easy_only.iter().map(|c| c.holds).collect();
        assert_eq!(holds, [Some(true), None, Some(true), None, None]);
        assert!(easy_only[1].line().starts_with("– every hard trial"));

        let none_succeed =
            paper_claims(&experiment(vec![], vec![trial(Hard, 0, 5.0, 150, 1)]), true);
        assert_eq!(none_succeed[4].holds, Some(false));
    }

    /// With pushing disabled (the ablation) the pushing claim is not
    /// tested: the trials' contacts are bumps, not the planner's pushes.
    #[test]
    fn the_pushing_claim_is_not_tested_without_pushing() {
        use Contingency::Hard;
        let hard = vec![trial(Hard, 0, 0.5, 150, 2), trial(Hard, 1, 0.5, 150, 1)];
        let with = paper_claims(&experiment(vec![], hard.clone()), true);
        assert_eq!(with[4].holds, Some(true));
        let without = paper_claims(&experiment(vec![], hard), false);
        assert_eq!(without[4].holds, None);
        assert!(
            without[4]
                .line()
                .starts_with("– hard trials succeed by pushing")
        );
        assert!(without[4].detail.contains("pushing disabled"));
        // The others are checked as before.
        assert_eq!(without[1].holds, with[1].holds);
    }
}
