# The paper's Theorem 2 holds for d = 1..4, yet the true loop of controller (17) diverges with a
# constant delay of 3 samples (ρ(Φ_3) = 1.0194). Design notes §3. auvform: rejected.
version: 1
name: theorem2-counterexample
followers: 4
topologies:
  - name: degraded
    leader: [1]
    edges: [[1, 2], [2, 1], [3, 1], [4, 3]]
gains: {alpha: 0.1728, beta: 1.4487, T: 0.5}
delay: {min: 1, max: 4, varying: true}
