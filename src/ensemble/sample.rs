//! The members' points in parameter space: a matrix of probabilities u in
//! (0, 1), one row per member and one column per parameter (independent
//! draws, or Latin hypercube strata), each mapped through its
//! distribution's inverse CDF. The generator is ChaCha8 seeded by the
//! spec's seed: the same spec gives the same members on every machine,
//! in every scheduler, run after run.

use super::spec::{Distribution, Sampling};
use rand_chacha::rand_core::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::Value;
use statrs::distribution::{ContinuousCDF, Normal};

/// A uniform draw in the open interval (0, 1): 53 random bits, centred in
/// their bin so neither end is reached.
fn unit(rng: &mut ChaCha8Rng) -> f64 {
    ((rng.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
}

/// `members` x `dims` probabilities, member-major.
pub fn probabilities(sampling: Sampling, members: usize, dims: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut u = vec![vec![0.0; dims]; members];
    match sampling {
        Sampling::MonteCarlo => {
            for row in &mut u {
                for x in row.iter_mut() {
                    *x = unit(&mut rng);
                }
            }
        }
        Sampling::LatinHypercube => {
            for k in 0..dims {
                // A random permutation of the strata (Fisher-Yates), then a
                // uniform point inside each member's stratum.
                let mut strata: Vec<usize> = (0..members).collect();
                for i in (1..members).rev() {
                    let j = (unit(&mut rng) * (i + 1) as f64) as usize;
                    strata.swap(i, j.min(i));
                }
                for (m, row) in u.iter_mut().enumerate() {
                    row[k] = (strata[m] as f64 + unit(&mut rng)) / members as f64;
                }
            }
        }
    }
    u
}

/// The CDF of N(mean, sd) at `lo` and `hi` (0 and 1 at infinite ends).
pub fn normal_mass(mean: f64, sd: f64, lo: f64, hi: f64) -> (f64, f64) {
    match Normal::new(mean, sd) {
        Ok(n) => (n.cdf(lo), n.cdf(hi)),
        Err(_) => (0.0, 0.0),
    }
}

/// The value of `d` at probability `u` in (0, 1).
pub fn inverse_cdf(d: &Distribution, u: f64) -> Value {
    match d {
        Distribution::Uniform { min, max } => number(min + u * (max - min)),
        Distribution::Normal { mean, sd, min, max } => {
            let n = Normal::new(*mean, *sd).expect("sd > 0 is checked by the spec");
            let lo = min.unwrap_or(f64::NEG_INFINITY);
            let hi = max.unwrap_or(f64::INFINITY);
            let (a, b) = (n.cdf(lo), n.cdf(hi));
            // Inside the truncation: the mass between the bounds, mapped.
            number(n.inverse_cdf(a + u * (b - a)).clamp(lo, hi))
        }
        Distribution::Discrete { values, weights } => {
            let w: Vec<f64> = match weights {
                Some(w) => w.clone(),
                None => vec![1.0; values.len()],
            };
            let total: f64 = w.iter().sum();
            let mut acc = 0.0;
            for (v, wi) in values.iter().zip(&w) {
                acc += wi / total;
                if u < acc {
                    return v.clone();
                }
            }
            // u within rounding of 1: the last value with any weight.
            let last = w.iter().rposition(|x| *x > 0.0).unwrap_or(values.len() - 1);
            values[last].clone()
        }
    }
}

fn number(x: f64) -> Value {
    serde_json::Number::from_f64(x).map_or(Value::Null, Value::Number)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_same_seed_draws_the_same_points_and_another_seed_does_not() {
        let a = probabilities(Sampling::LatinHypercube, 20, 2, 7);
        assert_eq!(a, probabilities(Sampling::LatinHypercube, 20, 2, 7));
        assert_ne!(a, probabilities(Sampling::LatinHypercube, 20, 2, 8));
        let m = probabilities(Sampling::MonteCarlo, 5, 3, 7);
        assert_eq!(m, probabilities(Sampling::MonteCarlo, 5, 3, 7));
    }

    #[test]
    fn latin_hypercube_puts_one_member_in_each_stratum_of_each_parameter() {
        let n = 17;
        let u = probabilities(Sampling::LatinHypercube, n, 3, 1);
        for k in 0..3 {
            let mut strata: Vec<usize> = u.iter().map(|r| (r[k] * n as f64) as usize).collect();
            strata.sort();
            assert_eq!(strata, (0..n).collect::<Vec<_>>(), "parameter {k}");
        }
    }

    #[test]
    fn inverse_cdfs_land_where_their_distributions_put_them() {
        let uni = Distribution::Uniform {
            min: 10.0,
            max: 30.0,
        };
        assert_eq!(inverse_cdf(&uni, 0.25).as_f64(), Some(15.0));
        let nor = Distribution::Normal {
            mean: 1.0,
            sd: 2.0,
            min: None,
            max: None,
        };
        assert!((inverse_cdf(&nor, 0.5).as_f64().unwrap() - 1.0).abs() < 1e-9);
        // One sd above the mean is the 84.13th percentile.
        let x = inverse_cdf(&nor, 0.841_344_746).as_f64().unwrap();
        assert!((x - 3.0).abs() < 1e-6, "{x}");
        let cut = Distribution::Normal {
            mean: 0.0,
            sd: 1.0,
            min: Some(0.0),
            max: None,
        };
        // The truncated half-normal's median is the full normal's 75th percentile.
        let med = inverse_cdf(&cut, 0.5).as_f64().unwrap();
        assert!((med - 0.674_489_75).abs() < 1e-6, "{med}");
        let dis = Distribution::Discrete {
            values: vec!["a".into(), "b".into(), "c".into()],
            weights: Some(vec![1.0, 0.0, 3.0]),
        };
        assert_eq!(inverse_cdf(&dis, 0.2), Value::from("a"));
        assert_eq!(inverse_cdf(&dis, 0.3), Value::from("c"));
        assert_eq!(inverse_cdf(&dis, 0.999_999_999_9), Value::from("c"));
    }
}
