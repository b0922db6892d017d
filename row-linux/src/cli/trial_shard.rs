//! `trial --shard K/N | auto [--shards N]`: which slice of the trial this
//! process runs, given or taken from the scheduler's environment.
//!
//! A Slurm array job sets `SLURM_ARRAY_TASK_ID`, `SLURM_ARRAY_TASK_MIN` and
//! `SLURM_ARRAY_TASK_COUNT` in every task: the shard is ID − MIN of COUNT.
//! A Kubernetes Indexed Job sets `JOB_COMPLETION_INDEX` in every pod; the
//! count is the Job's `completions`, which the pod is not told, so it is
//! given with `--shards N`.

use row_sim::shard::Shard;

use super::CliError;

/// The shard `--shard` (and `--shards`) name, reading the environment
/// through `var` for `auto`.
pub fn resolve(
    shard: Option<&str>,
    shards: Option<u64>,
    var: impl Fn(&str) -> Option<String>,
) -> Result<Shard, CliError> {
    let bad = |e: row_sim::shard::ShardError| CliError::BadInput(format!("--shard: {e}"));
    let shard = match shard {
        None => {
            return match shards {
                None => Ok(Shard::WHOLE),
                Some(_) => Err(CliError::BadInput(
                    "--shards N goes with --shard auto (a Kubernetes Indexed Job of N completions)"
                        .into(),
                )),
            };
        }
        Some("auto") => from_environment(shards, var)?,
        Some(text) => Shard::parse(text).map_err(bad)?,
    };
    if let Some(n) = shards {
        if n != shard.count {
            return Err(CliError::BadInput(format!(
                "--shards {n} disagrees with shard {shard}, which is one of {}",
                shard.count
            )));
        }
    }
    Ok(shard)
}

/// `--shard auto`: Slurm's array variables, else Kubernetes' index.
fn from_environment(
    shards: Option<u64>,
    var: impl Fn(&str) -> Option<String>,
) -> Result<Shard, CliError> {
    let number = |name: &str| -> Result<Option<u64>, CliError> {
        match var(name) {
            None => Ok(None),
            Some(text) => text.trim().parse::<u64>().map(Some).map_err(|_| {
                CliError::BadInput(format!(
                    "--shard auto: {name} is {text:?}, not a whole number"
                ))
            }),
        }
    };
    let checked = |index: u64, count: u64, from: &str| {
        Shard::new(index, count)
            .map_err(|e| CliError::BadInput(format!("--shard auto ({from}): {e}")))
    };
    if let Some(id) = number("SLURM_ARRAY_TASK_ID")? {
        let need = |name: &str| -> Result<u64, CliError> {
            number(name)?.ok_or_else(|| {
                CliError::BadInput(format!(
                    "--shard auto: SLURM_ARRAY_TASK_ID is set but {name} is not (run it as a Slurm array job, sbatch --array)"
                ))
            })
        };
        let min = need("SLURM_ARRAY_TASK_MIN")?;
        let count = need("SLURM_ARRAY_TASK_COUNT")?;
        let index = id.checked_sub(min).ok_or_else(|| {
            CliError::BadInput(format!(
                "--shard auto: SLURM_ARRAY_TASK_ID {id} is below SLURM_ARRAY_TASK_MIN {min}"
            ))
        })?;
        return checked(index, count, "Slurm array task");
    }
    if let Some(index) = number("JOB_COMPLETION_INDEX")? {
        let count = shards.ok_or_else(|| {
            CliError::BadInput(
                "--shard auto in a Kubernetes Indexed Job needs --shards N, the Job's completions"
                    .into(),
            )
        })?;
        return checked(index, count, "Kubernetes Indexed Job");
    }
    Err(CliError::BadInput(
        "--shard auto found neither a Slurm array job (SLURM_ARRAY_TASK_ID) nor a Kubernetes Indexed Job (JOB_COMPLETION_INDEX) in the environment; give --shard K/N".into(),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env<'a>(pairs: &'a [(&'a str, &'a str)]) -> impl Fn(&str) -> Option<String> + 'a {
        move |name| {
            pairs
                .iter()
                .find(|(k, _)| *k == name)
                .map(|(_, v)| v.to_string())
        }
    }

    /// A Slurm array task's id, the array's first id and its task count.
    fn slurm_task<'a>(id: &'a str, min: &'a str, count: &'a str) -> [(&'a str, &'a str); 3] {
        [
            ("SLURM_ARRAY_TASK_ID", id),
            ("SLURM_ARRAY_TASK_MIN", min),
            ("SLURM_ARRAY_TASK_COUNT", count),
        ]
    }

    fn err(r: Result<Shard, CliError>) -> String {
        match r {
            Err(CliError::BadInput(m)) => m,
            other => panic!("expected bad input, got {other:?}"),
        }
    }

    #[test]
    fn explicit_shards() {
        assert_eq!(resolve(None, None, env(&[])).unwrap(), Shard::WHOLE);
        assert_eq!(
            resolve(Some("3/8"), None, env(&[])).unwrap(),
            Shard { index: 3, count: 8 }
        );
        assert_eq!(
            resolve(Some("3/8"), Some(8), env(&[])).unwrap(),
            Shard { index: 3, count: 8 }
        );
        assert!(err(resolve(Some("8/8"), None, env(&[]))).contains("0 to 7"));
        assert!(err(resolve(Some("0/0"), None, env(&[]))).contains("0 shards"));
        assert!(err(resolve(Some("x"), None, env(&[]))).contains("K/N"));
        assert!(err(resolve(Some("1/8"), Some(4), env(&[]))).contains("--shards 4"));
        assert!(err(resolve(None, Some(4), env(&[]))).contains("--shard auto"));
    }

    #[test]
    fn slurm_array_tasks() {
        let task = slurm_task("12", "10", "4");
        assert_eq!(
            resolve(Some("auto"), None, env(&task)).unwrap(),
            Shard { index: 2, count: 4 }
        );
        let past = slurm_task("14", "10", "4");
        assert!(err(resolve(Some("auto"), None, env(&past))).contains("shard 4/4"));
        let no_count = [("SLURM_ARRAY_TASK_ID", "1"), ("SLURM_ARRAY_TASK_MIN", "0")];
        assert!(err(resolve(Some("auto"), None, env(&no_count))).contains("SLURM_ARRAY_TASK_COUNT"));
        let garbled = slurm_task("one", "0", "4");
        assert!(err(resolve(Some("auto"), None, env(&garbled))).contains("\"one\""));
        let zero = slurm_task("0", "0", "0");
        assert!(err(resolve(Some("auto"), None, env(&zero))).contains("0 shards"));
        let below = slurm_task("1", "2", "4");
        assert!(err(resolve(Some("auto"), None, env(&below))).contains("below"));
    }

    #[test]
    fn kubernetes_indexed_jobs() {
        let pod = [("JOB_COMPLETION_INDEX", "5")];
        assert_eq!(
            resolve(Some("auto"), Some(6), env(&pod)).unwrap(),
            Shard { index: 5, count: 6 }
        );
        assert!(err(resolve(Some("auto"), None, env(&pod))).contains("--shards N"));
        assert!(err(resolve(Some("auto"), Some(5), env(&pod))).contains("0 to 4"));
        assert!(err(resolve(Some("auto"), Some(0), env(&pod))).contains("0 shards"));
        let garbled = [("JOB_COMPLETION_INDEX", "")];
        assert!(err(resolve(Some("auto"), Some(5), env(&garbled))).contains("JOB_COMPLETION_INDEX"));
        assert!(err(resolve(Some("auto"), Some(5), env(&[]))).contains("neither"));
    }
}
