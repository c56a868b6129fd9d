#pragma once
// Typed writer and reader over a Participant. Readers hand samples over from the DDS listener
// thread either to a callback (which must be quick: store and return) or to an internal queue
// that take() drains. Neither ever blocks a control loop.

#include <fastdds/dds/core/status/PublicationMatchedStatus.hpp>
#include <fastdds/dds/core/status/SubscriptionMatchedStatus.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "iwm/dds/participant.hpp"
#include "iwm/dds/qos.hpp"
#include "iwm/dds/topics.hpp"

namespace iwm::dds {

namespace detail {
/// Polls `count()` until it reaches `n` or `timeout` passes.
template <class F>
bool wait_until_count(F count, std::size_t n, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (count() < n) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}
}  // namespace detail

template <class T>
class Writer {
 public:
  Writer(Participant& p, const Topic<T>& topic) : Writer(p, topic, writer_qos(p, topic.qos)) {}
  Writer(Participant& p, const Topic<T>& topic, const eprosima::fastdds::dds::DataWriterQos& qos)
      : participant_(p) {
    using PS = typename PubSubOf<T>::type;
    auto* t = p.topic(topic.name, eprosima::fastdds::dds::TypeSupport(new PS()));
    writer_ = p.publisher()->create_datawriter(t, qos, &listener_,
                                               eprosima::fastdds::dds::StatusMask::publication_matched());
    if (writer_ == nullptr) throw DdsError(std::string("cannot create writer on ") + topic.name);
  }
  ~Writer() {
    if (writer_ != nullptr) {
      writer_->set_listener(nullptr);
      participant_.publisher()->delete_datawriter(writer_);
    }
  }
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  /// Publishes one sample; false when the middleware refused it (logged by the caller).
  bool write(const T& sample) { return writer_->write(const_cast<T*>(&sample)); }
  /// Unregisters (and so disposes) the instance of `sample`'s key: a late-joining reader then
  /// gets no data for it. Commands are retired this way once answered, so an executor that
  /// restarts is not handed old commands again by the transient-local history.
  bool retire(const T& sample) {
    return writer_->unregister_instance(const_cast<T*>(&sample), eprosima::fastdds::dds::HANDLE_NIL) ==
           eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK;
  }
  /// Number of matched readers right now.
  std::size_t matched() const { return static_cast<std::size_t>(listener_.matched.load()); }
  bool wait_for_matched(std::size_t n, std::chrono::milliseconds timeout) const {
    return detail::wait_until_count([this] { return matched(); }, n, timeout);
  }
  /// Blocks until every reliable reader acknowledged what was written, or timeout.
  bool wait_for_acknowledgments(std::chrono::milliseconds timeout) {
    return writer_->wait_for_acknowledgments(
               eprosima::fastrtps::Duration_t(static_cast<int32_t>(timeout.count() / 1000),
                                              static_cast<uint32_t>((timeout.count() % 1000) * 1000000))) ==
           eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK;
  }
  eprosima::fastdds::dds::DataWriter* get() const { return writer_; }

 private:
  struct Listener : eprosima::fastdds::dds::DataWriterListener {
    void on_publication_matched(eprosima::fastdds::dds::DataWriter*,
                                const eprosima::fastdds::dds::PublicationMatchedStatus& s) override {
      matched.store(s.current_count);
    }
    std::atomic<int> matched{0};
  };
  Participant& participant_;
  Listener listener_;
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
};

template <class T>
class Reader {
 public:
  /// Takes the sample by non-const reference: a callback that keeps it (a 5 MB cloud) may move
  /// from it instead of copying; one taking `const T&` works as well.
  using Callback = std::function<void(T&)>;
  /// A callback that also gets the sample's SampleInfo (who wrote it: sample_identity).
  using InfoCallback = std::function<void(T&, const eprosima::fastdds::dds::SampleInfo&)>;

  /// With a callback, every valid sample goes to it (listener thread); without, samples queue
  /// (at most `queue_limit`, oldest dropped) for take().
  Reader(Participant& p, const Topic<T>& topic, Callback on_sample = {},
         std::size_t queue_limit = 1000)
      : Reader(p, topic, reader_qos(p, topic.qos), std::move(on_sample), queue_limit) {}
  Reader(Participant& p, const Topic<T>& topic, const eprosima::fastdds::dds::DataReaderQos& qos,
         Callback on_sample, std::size_t queue_limit = 1000)
      : Reader(p, topic, qos, InfoCallback{}, queue_limit, std::move(on_sample)) {}
  /// Every valid sample with its SampleInfo to `on_sample` (listener thread).
  static std::unique_ptr<Reader> with_info(Participant& p, const Topic<T>& topic,
                                           InfoCallback on_sample) {
    return std::unique_ptr<Reader>(
        new Reader(p, topic, reader_qos(p, topic.qos), std::move(on_sample), 1000, Callback{}));
  }

 private:
  Reader(Participant& p, const Topic<T>& topic, const eprosima::fastdds::dds::DataReaderQos& qos,
         InfoCallback with_info, std::size_t queue_limit, Callback on_sample)
      : participant_(p), listener_(std::move(on_sample), queue_limit) {
    listener_.info_callback = std::move(with_info);
    using PS = typename PubSubOf<T>::type;
    auto* t = p.topic(topic.name, eprosima::fastdds::dds::TypeSupport(new PS()));
    reader_ = p.subscriber()->create_datareader(t, qos, &listener_);
    if (reader_ == nullptr) throw DdsError(std::string("cannot create reader on ") + topic.name);
  }

 public:
  ~Reader() {
    if (reader_ != nullptr) {
      reader_->set_listener(nullptr);
      participant_.subscriber()->delete_datareader(reader_);
    }
  }
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  /// Drains the queue (empty when a callback was given).
  std::vector<T> take() {
    std::lock_guard<std::mutex> lock(listener_.mutex);
    std::vector<T> out(std::make_move_iterator(listener_.queue.begin()),
                       std::make_move_iterator(listener_.queue.end()));
    listener_.queue.clear();
    return out;
  }
  /// Waits up to `timeout` for a queued sample and pops the oldest.
  std::optional<T> take_one(std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lock(listener_.mutex);
    if (!listener_.cv.wait_for(lock, timeout, [this] { return !listener_.queue.empty(); })) {
      return std::nullopt;
    }
    T s = std::move(listener_.queue.front());
    listener_.queue.pop_front();
    return s;
  }
  std::size_t matched() const { return static_cast<std::size_t>(listener_.matched.load()); }
  bool wait_for_matched(std::size_t n, std::chrono::milliseconds timeout) const {
    return detail::wait_until_count([this] { return matched(); }, n, timeout);
  }
  /// Samples received so far (valid data only) and samples the middleware reported lost.
  std::uint64_t received() const { return listener_.received.load(); }
  std::uint64_t lost() const { return listener_.lost.load(); }
  eprosima::fastdds::dds::DataReader* get() const { return reader_; }

 private:
  struct Listener : eprosima::fastdds::dds::DataReaderListener {
    Listener(Callback cb, std::size_t limit) : callback(std::move(cb)), queue_limit(limit) {}
    void on_data_available(eprosima::fastdds::dds::DataReader* r) override {
      eprosima::fastdds::dds::SampleInfo info;
      T sample;
      while (r->take_next_sample(&sample, &info) ==
             eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data) continue;
        received.fetch_add(1);
        if (info_callback) {
          info_callback(sample, info);
        } else if (callback) {
          callback(sample);
        } else {
          std::lock_guard<std::mutex> lock(mutex);
          if (queue.size() >= queue_limit) queue.pop_front();
          queue.push_back(std::move(sample));
          cv.notify_all();
        }
      }
    }
    void on_subscription_matched(eprosima::fastdds::dds::DataReader*,
                                 const eprosima::fastdds::dds::SubscriptionMatchedStatus& s) override {
      matched.store(s.current_count);
    }
    void on_sample_lost(eprosima::fastdds::dds::DataReader*,
                        const eprosima::fastdds::dds::SampleLostStatus& s) override {
      lost.store(static_cast<std::uint64_t>(s.total_count));
    }
    Callback callback;
    InfoCallback info_callback;
    std::size_t queue_limit;
    std::mutex mutex;
    std::condition_variable cv;
    std::deque<T> queue;
    std::atomic<int> matched{0};
    std::atomic<std::uint64_t> received{0};
    std::atomic<std::uint64_t> lost{0};
  };
  Participant& participant_;
  Listener listener_;
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
};

}  // namespace iwm::dds
