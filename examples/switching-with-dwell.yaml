# The same two topologies, but the fleet promises to keep each topology for at least 40 samples.
# Arbitrary switching diverges; switching no faster than the dwell time is certified.
version: 1
name: switching-with-dwell
followers: 2
topologies:
  - name: ring
    leader: [1]
    edges: [[1, 2], [2, 1]]
  - name: star
    leader: [1, 2]
    edges: [[2, 1]]
gains: {alpha: 0.67084, beta: 0.81483, T: 0.69590}
switching: {dwell: 40}
