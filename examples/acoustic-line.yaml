version: 1
name: acoustic-line
followers: 6
topologies:
  - name: line
    leader: [1]                              # follower 1 hears the leader
    edges: [[1, 2], [2, 1], [2, 3], [3, 2], [3, 4], [4, 3],
            [4, 5], [5, 4], [5, 6], [6, 5]]  # [receiver, sender]: two-way links
gains: {alpha: 0.068, beta: 0.272, T: 0.2}   # the paper's gains, controller (17); T in seconds
delay: {min_s: 0.2, max_s: 1.0}              # acoustic latency in seconds, varying
