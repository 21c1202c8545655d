version: 1
name: acoustic-line
followers: 3
topologies:
  - name: line
    leader: [1]                              # follower 1 hears the leader
    edges: [[1, 2], [2, 1], [2, 3], [3, 2]]  # [receiver, sender]: two-way links
gains: {alpha: 0.1, beta: 0.5, T: 0.2}       # controller (17); T in seconds
delay: {min_s: 0.2, max_s: 0.6}              # acoustic latency in seconds, varying
