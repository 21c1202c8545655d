# The age model of a delay (docs/format.md "The age model of a delay", docs/theory.md §10). Two
# followers hearing each other, the leader linked to follower 1, a delay of 1 to 4 samples.
# Under the paper's model (any jump, delete max_increase) auvform rejects the file: the delays
# 1, 4, 3, repeated, grow ×1.0092 per step, but that sequence jumps from 1 to 4 samples, which
# an acoustic link cannot do (the held packet ages by one sample per sample). With
# max_increase: 1 no closed walk of the allowed transitions found grows (the best found decays
# ×0.996523 per step, a sawtooth barely slower than a constant delay of 1 at ×0.996520), the
# confirming runs with random age-model delays shrink, and the verdict is inconclusive: that
# witness is gone, but no quadratic function per delay node was found to prove stability.
version: 1
name: age-model
followers: 2
topologies:
  - name: pair
    leader: [1]
    edges: [[1, 2], [2, 1]]
gains: {alpha: 0.0635, beta: 3.6644, T: 0.2}
delay: {min: 1, max: 4, varying: true, max_increase: 1}
