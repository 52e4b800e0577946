#pragma once
// Messages for roscpp to deserialise into (SubscribeOptions' factory), recycled once their last
// holder lets go. A recycled message keeps its vectors' capacity, so deserialising the next one of
// the same shape allocates nothing: a request batch costs no allocation per job.
#include <boost/shared_ptr.hpp>

#include <memory>
#include <mutex>
#include <vector>

namespace eqd {

template <typename Message>
class MessagePool {
 public:
  // Keeps at most `keep` idle messages (the rest are freed).
  explicit MessagePool(std::size_t keep) : shelf_(std::make_shared<Shelf>()) { shelf_->keep = keep; }

  boost::shared_ptr<Message> make() const {
    std::unique_ptr<Message> m = shelf_->take();
    if (!m) m = std::make_unique<Message>();
    // The deleter holds the shelf, so a message may outlive the pool.
    std::shared_ptr<Shelf> shelf = shelf_;
    return boost::shared_ptr<Message>(m.release(), [shelf](Message* p) { shelf->put(p); });
  }

 private:
  struct Shelf {
    std::mutex mutex;
    std::vector<std::unique_ptr<Message>> idle;
    std::size_t keep = 0;
    std::unique_ptr<Message> take() {
      std::lock_guard<std::mutex> lock(mutex);
      if (idle.empty()) return nullptr;
      std::unique_ptr<Message> m = std::move(idle.back());
      idle.pop_back();
      return m;
    }
    void put(Message* p) {
      std::unique_ptr<Message> m(p);
      std::lock_guard<std::mutex> lock(mutex);
      if (idle.size() < keep) idle.push_back(std::move(m));
    }
  };
  std::shared_ptr<Shelf> shelf_;
};

}  // namespace eqd
