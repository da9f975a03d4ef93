// robobim/BagRecorder: records topics to a rosbag from inside the
// simulator's nodelet manager. `rosbag record` subscribes with a fixed
// queue of 100 messages per topic over TCP, so at 400 Hz (IMU) and 1 kHz
// (/clock), faster than real time, any stall of the recorder drops bursts;
// this recorder gets the messages in-process with deep queues and writes
// them on its own thread, and says at the end how many it recorded.
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <rosbag/bag.h>
#include <std_msgs/Bool.h>
#include <topic_tools/shape_shifter.h>

#include <atomic>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <map>
#include <mutex>
#include <thread>

namespace robobim {
namespace sim {

class BagRecorderNodelet : public nodelet::Nodelet {
 public:
  ~BagRecorderNodelet() override { stop(); }

 private:
  struct Item {
    std::string topic;
    ros::Time time;
    topic_tools::ShapeShifter::ConstPtr msg;
    boost::shared_ptr<ros::M_string> header;
  };

  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    std::vector<std::string> topics;
    std::string compression;
    int queue;
    pnh.param<std::string>("bag", path_, "robobim.bag");
    pnh.param("topics", topics, std::vector<std::string>{});
    pnh.param<std::string>("compression", compression, "lz4");
    pnh.param("queue_size", queue, 20000);
    // The first message of this topic means the recording has begun: a
    // latched sim/recorder_ready tells the route driver it may start (else
    // the bag can miss the start of the run on a loaded machine).
    pnh.param<std::string>("ready_topic", ready_topic_, "/sim/ground_truth/odom");
    if (topics.empty()) {
      NODELET_FATAL("BagRecorder: ~topics (list of topic names) is empty");
      return;
    }
    try {
      bag_.open(path_ + ".active", rosbag::bagmode::Write);
      if (compression == "lz4") bag_.setCompression(rosbag::compression::LZ4);
      else if (compression == "bz2") bag_.setCompression(rosbag::compression::BZ2);
      else if (compression != "none") throw rosbag::BagException("~compression must be lz4, bz2 or none");
    } catch (const rosbag::BagException& e) {
      NODELET_FATAL("BagRecorder: cannot write '%s.active': %s", path_.c_str(), e.what());
      return;
    }
    open_ = true;
    ready_pub_ = nh.advertise<std_msgs::Bool>("sim/recorder_ready", 1, true);
    writer_ = std::thread(&BagRecorderNodelet::write, this);
    for (const auto& t : topics) {
      ros::SubscribeOptions ops;
      ops.topic = t;
      ops.queue_size = queue;
      ops.md5sum = ros::message_traits::md5sum<topic_tools::ShapeShifter>();
      ops.datatype = ros::message_traits::datatype<topic_tools::ShapeShifter>();
      ops.helper = boost::make_shared<ros::SubscriptionCallbackHelperT<
          const ros::MessageEvent<topic_tools::ShapeShifter const>&>>(
          [this, t](const ros::MessageEvent<topic_tools::ShapeShifter const>& e) { onMessage(t, e); });
      ops.transport_hints = ros::TransportHints().tcpNoDelay();
      subs_.push_back(nh.subscribe(ops));
    }
    NODELET_INFO("BagRecorder: recording %zu topics to %s", topics.size(), path_.c_str());
  }

  void onMessage(const std::string& topic, const ros::MessageEvent<topic_tools::ShapeShifter const>& e) {
    Item item{topic, ros::Time::now(), e.getConstMessage(), e.getConnectionHeaderPtr()};
    {
      std::lock_guard<std::mutex> lock(mutex_);
      queue_.push_back(std::move(item));
    }
    ready_.notify_one();
    if (!announced_ && (ready_topic_.empty() || topic == ready_topic_)) {
      announced_ = true;
      std_msgs::Bool b;
      b.data = true;
      ready_pub_.publish(b);
      NODELET_INFO("BagRecorder: recording (first message on %s)", topic.c_str());
    }
  }

  void write() {
    for (;;) {
      std::deque<Item> batch;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        ready_.wait(lock, [&] { return !queue_.empty() || stopping_; });
        if (queue_.empty() && stopping_) return;
        batch.swap(queue_);
      }
      for (const auto& it : batch) {
        try {
          bag_.write(it.topic, it.time.isZero() ? ros::TIME_MIN : it.time, it.msg, it.header);
          ++counts_[it.topic];
        } catch (const rosbag::BagException& e) {
          NODELET_ERROR_THROTTLE(5.0, "BagRecorder: write to %s failed: %s", path_.c_str(), e.what());
        }
      }
    }
  }

  void stop() {
    if (!open_) return;
    subs_.clear();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stopping_ = true;
    }
    ready_.notify_all();
    if (writer_.joinable()) writer_.join();
    bag_.close();
    std::rename((path_ + ".active").c_str(), path_.c_str());
    std::string summary;
    for (const auto& kv : counts_) summary += " " + kv.first + " " + std::to_string(kv.second);
    ROS_INFO("BagRecorder: closed %s:%s", path_.c_str(), summary.c_str());
    open_ = false;
  }

  std::string path_;
  rosbag::Bag bag_;
  bool open_ = false, stopping_ = false;
  std::vector<ros::Subscriber> subs_;
  ros::Publisher ready_pub_;
  std::string ready_topic_;
  std::atomic<bool> announced_{false};
  std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<Item> queue_;
  std::thread writer_;
  std::map<std::string, uint64_t> counts_;
};

}  // namespace sim
}  // namespace robobim

PLUGINLIB_EXPORT_CLASS(robobim::sim::BagRecorderNodelet, nodelet::Nodelet)
