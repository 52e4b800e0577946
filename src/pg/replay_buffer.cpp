#include "replay_buffer.hpp"

#include <algorithm>
#include <cstring>
#include <istream>
#include <ostream>
#include <stdexcept>
#include <string>

#include "extract_qd/core/binary_io.hpp"
#include "td3_networks.hpp"

namespace eqd::pg {

namespace {

void put_floats(std::ostream& out, const std::vector<float>& values) {
  binary::put<std::uint64_t>(out, values.size());
  out.write(reinterpret_cast<const char*>(values.data()), static_cast<std::streamsize>(values.size() * sizeof(float)));
}

std::vector<float> get_floats(std::istream& in, std::uint64_t expected, const char* what) {
  const auto n = binary::get<std::uint64_t>(in);
  if (n != expected)
    throw std::runtime_error(std::string("checkpoint is damaged (replay buffer ") + what + ": " + std::to_string(n) +
                             " values, expected " + std::to_string(expected) + ")");
  std::vector<float> values(n);
  if (!in.read(reinterpret_cast<char*>(values.data()), static_cast<std::streamsize>(n * sizeof(float))))
    throw std::runtime_error("checkpoint is truncated");
  return values;
}

// Rows `rows` of a row-major matrix with `width` columns, as a [rows.size(), width] tensor.
torch::Tensor gather_rows(const std::vector<float>& matrix, std::size_t width, const std::vector<std::size_t>& rows) {
  torch::Tensor out =
      torch::empty({static_cast<std::int64_t>(rows.size()), static_cast<std::int64_t>(width)}, torch::kFloat32);
  float* p = out.data_ptr<float>();
  for (std::size_t r : rows) {
    std::memcpy(p, matrix.data() + r * width, width * sizeof(float));
    p += width;
  }
  return out;
}

}  // namespace

ReplayBuffer::ReplayBuffer(std::size_t capacity, int observation_size, int action_size)
    : capacity_(capacity),
      observation_size_(static_cast<std::size_t>(observation_size)),
      action_size_(static_cast<std::size_t>(action_size)) {
  if (capacity_ < 1 || observation_size < 1 || action_size < 1)
    throw std::invalid_argument("replay buffer needs a capacity and sizes >= 1");
}

void ReplayBuffer::append_row(const float* observation, const float* action, float reward,
                              const float* next_observation, float done) {
  if (size_ < capacity_) {  // still growing: next_ == size_
    observations_.insert(observations_.end(), observation, observation + observation_size_);
    actions_.insert(actions_.end(), action, action + action_size_);
    rewards_.push_back(reward);
    next_observations_.insert(next_observations_.end(), next_observation, next_observation + observation_size_);
    dones_.push_back(done);
    ++size_;
  } else {
    std::copy(observation, observation + observation_size_, observations_.begin() + next_ * observation_size_);
    std::copy(action, action + action_size_, actions_.begin() + next_ * action_size_);
    rewards_[next_] = reward;
    std::copy(next_observation, next_observation + observation_size_,
              next_observations_.begin() + next_ * observation_size_);
    dones_[next_] = done;
  }
  next_ = (next_ + 1) % capacity_;
}

void ReplayBuffer::add(const Trajectory& t) {
  const std::size_t steps = t.steps;
  if (t.observations.size() != (steps + 1) * observation_size_ || t.actions.size() != steps * action_size_ ||
      t.rewards.size() != steps)
    throw std::invalid_argument("trajectory does not fit the replay buffer's observation and action sizes");
  for (std::size_t s = 0; s < steps; ++s) {
    const float* observation = t.observations.data() + s * observation_size_;
    const float done = (s + 1 == steps && t.terminated) ? 1.0f : 0.0f;
    append_row(observation, t.actions.data() + s * action_size_, t.rewards[s], observation + observation_size_, done);
  }
}

std::vector<std::size_t> ReplayBuffer::draw_rows(Rng& rng, std::size_t batch) const {
  if (size_ == 0) throw std::logic_error("sampling from an empty replay buffer");
  std::vector<std::size_t> rows(batch);
  for (std::size_t& r : rows) r = static_cast<std::size_t>(uniform_index(rng, size_));
  return rows;
}

TransitionBatch ReplayBuffer::sample(Rng& rng, std::size_t batch) const {
  const std::vector<std::size_t> rows = draw_rows(rng, batch);
  TransitionBatch b;
  b.observations = gather_rows(observations_, observation_size_, rows);
  b.actions = gather_rows(actions_, action_size_, rows);
  b.rewards = gather_rows(rewards_, 1, rows);
  b.next_observations = gather_rows(next_observations_, observation_size_, rows);
  b.dones = gather_rows(dones_, 1, rows);
  return b;
}

torch::Tensor ReplayBuffer::sample_observations(Rng& rng, std::size_t batch) const {
  return gather_rows(observations_, observation_size_, draw_rows(rng, batch));
}

torch::Tensor ReplayBuffer::observation_rows(std::size_t begin, std::size_t end) const {
  end = std::min(end, size_);
  begin = std::min(begin, end);
  torch::Tensor out = torch::empty(
      {static_cast<std::int64_t>(end - begin), static_cast<std::int64_t>(observation_size_)}, torch::kFloat32);
  std::copy(observations_.begin() + static_cast<std::ptrdiff_t>(begin * observation_size_),
            observations_.begin() + static_cast<std::ptrdiff_t>(end * observation_size_), out.data_ptr<float>());
  return out;
}

void ReplayBuffer::write_state(std::ostream& out) const {
  binary::put<std::uint64_t>(out, capacity_);
  binary::put<std::uint64_t>(out, observation_size_);
  binary::put<std::uint64_t>(out, action_size_);
  binary::put<std::uint64_t>(out, size_);
  binary::put<std::uint64_t>(out, next_);
  put_floats(out, observations_);
  put_floats(out, actions_);
  put_floats(out, rewards_);
  put_floats(out, next_observations_);
  put_floats(out, dones_);
}

void ReplayBuffer::read_state(std::istream& in) {
  const auto capacity = binary::get<std::uint64_t>(in);
  const auto observation_size = binary::get<std::uint64_t>(in);
  const auto action_size = binary::get<std::uint64_t>(in);
  if (capacity != capacity_ || observation_size != observation_size_ || action_size != action_size_)
    throw std::runtime_error("checkpoint is damaged (replay buffer of capacity " + std::to_string(capacity) + ", " +
                             std::to_string(observation_size) + " observations, " + std::to_string(action_size) +
                             " actions; this learner has " + std::to_string(capacity_) + ", " +
                             std::to_string(observation_size_) + ", " + std::to_string(action_size_) + ")");
  const auto size = binary::get<std::uint64_t>(in);
  const auto next = binary::get<std::uint64_t>(in);
  // Growing, next == size; full, any row.
  if (size > capacity_ || next >= capacity_ || (size < capacity_ && next != size))
    throw std::runtime_error("checkpoint is damaged (replay buffer size " + std::to_string(size) + ", position " +
                             std::to_string(next) + ")");
  std::vector<float> observations = get_floats(in, size * observation_size_, "observations");
  std::vector<float> actions = get_floats(in, size * action_size_, "actions");
  std::vector<float> rewards = get_floats(in, size, "rewards");
  std::vector<float> next_observations = get_floats(in, size * observation_size_, "next observations");
  std::vector<float> dones = get_floats(in, size, "dones");
  size_ = size;
  next_ = next;
  observations_ = std::move(observations);
  actions_ = std::move(actions);
  rewards_ = std::move(rewards);
  next_observations_ = std::move(next_observations);
  dones_ = std::move(dones);
}

}  // namespace eqd::pg
