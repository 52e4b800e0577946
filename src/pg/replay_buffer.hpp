#pragma once
// Private to src/pg: the TD3 learner's bounded replay buffer of float32 transitions.
#include <cstddef>
#include <cstdint>
#include <iosfwd>
#include <vector>

#include <torch/torch.h>

#include "extract_qd/core/policy_gradient.hpp"
#include "extract_qd/core/random.hpp"

namespace eqd::pg {

// One batch of transitions as [batch, width] float tensors (rewards and dones are [batch, 1]).
struct TransitionBatch {
  torch::Tensor observations;
  torch::Tensor actions;
  torch::Tensor rewards;  // unscaled: reward_scaling applies in the critic's target
  torch::Tensor next_observations;
  torch::Tensor dones;  // 1 for a terminal transition (no bootstrap), else 0
};

// A ring of transitions: rows are appended until `capacity`, then the oldest row is
// overwritten. Storage grows with the content, so a large capacity costs nothing up front.
class ReplayBuffer {
 public:
  ReplayBuffer(std::size_t capacity, int observation_size, int action_size);

  // Step t of the trajectory becomes (obs t, action t, reward t, obs t+1, done), done only for
  // the last step of a terminated episode. Throws std::invalid_argument if the trajectory's
  // sizes do not fit (the learner must never read past a row).
  void add(const Trajectory& trajectory);

  std::size_t size() const { return size_; }
  std::size_t capacity() const { return capacity_; }

  // `batch` rows drawn uniformly with replacement (uniform_index, one draw per row). Needs size() >= 1.
  TransitionBatch sample(Rng& rng, std::size_t batch) const;
  // Only the observations of `batch` rows drawn as above (the same draws sample() makes).
  torch::Tensor sample_observations(Rng& rng, std::size_t batch) const;
  // The observations of rows begin .. end-1 (end <= size()), no randomness.
  torch::Tensor observation_rows(std::size_t begin, std::size_t end) const;

  // Content, size and write position, bit for bit. read_state leaves the buffer unchanged when
  // it throws (std::runtime_error: "checkpoint is damaged (...)" / "checkpoint is truncated").
  void write_state(std::ostream& out) const;
  void read_state(std::istream& in);

 private:
  void append_row(const float* observation, const float* action, float reward, const float* next_observation,
                  float done);
  std::vector<std::size_t> draw_rows(Rng& rng, std::size_t batch) const;

  std::size_t capacity_;
  std::size_t observation_size_;
  std::size_t action_size_;
  std::size_t size_ = 0;
  std::size_t next_ = 0;                  // row the next transition goes to
  std::vector<float> observations_;       // size_ x observation_size_
  std::vector<float> actions_;            // size_ x action_size_
  std::vector<float> rewards_;            // size_
  std::vector<float> next_observations_;  // size_ x observation_size_
  std::vector<float> dones_;              // size_
};

}  // namespace eqd::pg
