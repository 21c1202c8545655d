# Two topologies, each stable on its own (ρ(P) = 0.9526 and 0.8705, Theorem 1 holds for both),
# but switching 1,1,1,1,1,2,2,... diverges by ×1.00815 per step. Design notes §4. auvform: rejected.
version: 1
name: switching-counterexample
followers: 2
topologies:
  - name: ring
    leader: [1]
    edges: [[1, 2], [2, 1]]
  - name: star
    leader: [1, 2]
    edges: [[2, 1]]
gains: {alpha: 0.67084, beta: 0.81483, T: 0.69590}
