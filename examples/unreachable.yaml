# Followers 3 and 4 only talk to each other: nothing they hear leads back to the leader.
version: 1
name: unreachable
followers: 4
topologies:
  - name: split
    leader: [1]
    edges: [[2, 1], [3, 4], [4, 3]]
gains: {alpha: 0.25, beta: 0.92, T: 0.2}
