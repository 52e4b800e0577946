#include "extract_qd/ros/master_watch.hpp"

#include <ros/connection_manager.h>
#include <ros/master.h>
#include <ros/network.h>
#include <ros/publication.h>
#include <ros/ros.h>
#include <ros/topic_manager.h>
#include <ros/xmlrpc_manager.h>

#include <chrono>
#include <set>

namespace eqd {

namespace {

bool call(const std::string& method, XmlRpc::XmlRpcValue& args, XmlRpc::XmlRpcValue& payload) {
  XmlRpc::XmlRpcValue result;
  return ros::master::execute(method, args, result, payload, false);
}

XmlRpc::XmlRpcValue args(std::initializer_list<std::string> values) {
  XmlRpc::XmlRpcValue a;
  int i = 0;
  for (const std::string& v : values) a[i++] = v;
  return a;
}

// Tells this node's own slave API (publisherUpdate, as the master would) of the publishers the new
// master answered our registration with: the master announces only those that register after us,
// so one that registered before (a worker started while we had not noticed the restart yet) would
// never be connected. The links we have are added to the list: an update without them would drop
// the connections to publishers that have not registered with the new master yet.
void announce_publishers(const std::string& me, const std::string& api, const std::string& topic,
                         XmlRpc::XmlRpcValue& from_master) {
  std::set<std::string> uris;
  if (from_master.getType() == XmlRpc::XmlRpcValue::TypeArray)
    for (int i = 0; i < from_master.size(); ++i)
      if (from_master[i].getType() == XmlRpc::XmlRpcValue::TypeString) uris.insert(from_master[i]);
  std::string host;
  std::uint32_t port = 0;
  if (!ros::network::splitURI(api, host, port)) return;
  XmlRpc::XmlRpcClient self(host.c_str(), static_cast<int>(port), "/");
  XmlRpc::XmlRpcValue info;
  XmlRpc::XmlRpcValue me_only = args({me});
  // getBusInfo: [code, status, [[id, publisher URI, direction, transport, topic, connected, ...]]]
  if (!self.execute("getBusInfo", me_only, info) || info.getType() != XmlRpc::XmlRpcValue::TypeArray ||
      info.size() < 3 || info[2].getType() != XmlRpc::XmlRpcValue::TypeArray)
    return;  // without our links, an update could drop them: leave it to the master's own updates
  for (int i = 0; i < info[2].size(); ++i) {
    XmlRpc::XmlRpcValue& c = info[2][i];
    if (c.getType() == XmlRpc::XmlRpcValue::TypeArray && c.size() >= 5 &&
        c[1].getType() == XmlRpc::XmlRpcValue::TypeString && c[2].getType() == XmlRpc::XmlRpcValue::TypeString &&
        c[4].getType() == XmlRpc::XmlRpcValue::TypeString && std::string(c[2]) == "i" && std::string(c[4]) == topic)
      uris.insert(c[1]);
  }
  XmlRpc::XmlRpcValue update;
  update[0] = me;
  update[1] = topic;
  update[2].setSize(static_cast<int>(uris.size()));
  int k = 0;
  for (const std::string& u : uris) update[2][k++] = u;
  XmlRpc::XmlRpcValue result;
  self.execute("publisherUpdate", update, result);
}

}  // namespace

MasterWatch::MasterWatch(std::vector<Subscription> subscriptions, std::vector<std::string> services, double period_s,
                         Notify notify)
    : subscriptions_(std::move(subscriptions)),
      services_(std::move(services)),
      period_s_(period_s),
      notify_(std::move(notify)) {
  XmlRpc::XmlRpcValue a = args({ros::this_node::getName()});
  XmlRpc::XmlRpcValue pid;
  if (call("getPid", a, pid) && pid.getType() == XmlRpc::XmlRpcValue::TypeInt) pid_ = static_cast<int>(pid);
  thread_ = std::thread([this] { loop(); });
}

MasterWatch::~MasterWatch() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  thread_.join();
}

void MasterWatch::loop() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (!stop_) {
    wake_.wait_for(lock, std::chrono::duration<double>(period_s_), [&] { return stop_; });
    if (stop_) break;
    lock.unlock();
    check_once();
    lock.lock();
  }
}

bool MasterWatch::check_once() {
  // A node shutting down unregisters itself: the master then rightly forgets it.
  if (!ros::ok() || ros::isShuttingDown()) return false;
  const std::string me = ros::this_node::getName();
  XmlRpc::XmlRpcValue a = args({me});
  XmlRpc::XmlRpcValue pid;
  if (!call("getPid", a, pid) || pid.getType() != XmlRpc::XmlRpcValue::TypeInt) {
    if (!unreachable_ && notify_)
      notify_(true, "the ROS master at " + ros::master::getURI() +
                        " is unreachable; the run goes on over its existing connections (waiting for a master)");
    unreachable_ = true;
    return false;
  }
  const int now_pid = static_cast<int>(pid);
  // A master that does not know this node (a new one, even with a recycled pid) or a new pid.
  XmlRpc::XmlRpcValue lookup_args = args({me, me});
  XmlRpc::XmlRpcValue uri;
  const bool known = call("lookupNode", lookup_args, uri);
  if (known && now_pid == pid_) {
    unreachable_ = false;
    strikes_ = 0;
    return true;
  }
  // Twice in a row, so that a registration under way or a shutdown starting is not taken for a
  // new master.
  if (++strikes_ < 2 || !ros::ok() || ros::isShuttingDown()) return false;
  strikes_ = 0;
  const int old_pid = pid_;
  pid_ = now_pid;
  unreachable_ = false;
  const std::size_t n = register_again();
  ++registrations_;
  if (notify_)
    notify_(false, "the ROS master restarted (pid " + std::to_string(old_pid) + " -> " + std::to_string(now_pid) +
                       "): registered again with " + ros::master::getURI() + " (" + std::to_string(n) +
                       " publications, subscriptions and services)");
  return true;
}

std::size_t MasterWatch::register_again() {
  const std::string me = ros::this_node::getName();
  const std::string api = ros::XMLRPCManager::instance()->getServerURI();
  std::size_t n = 0;
  XmlRpc::XmlRpcValue payload;
  std::vector<std::string> topics;
  ros::TopicManager::instance()->getAdvertisedTopics(topics);  // includes /rosout
  for (const std::string& topic : topics) {
    const ros::PublicationPtr p = ros::TopicManager::instance()->lookupPublication(topic);
    if (!p) continue;
    XmlRpc::XmlRpcValue a = args({me, topic, p->getDataType(), api});
    n += call("registerPublisher", a, payload) ? 1 : 0;
  }
  for (const Subscription& s : subscriptions_) {
    // The master answers with the publishers it knows; those that register later are announced
    // to this node by the master itself (publisherUpdate).
    XmlRpc::XmlRpcValue a = args({me, s.topic, s.datatype, api});
    if (!call("registerSubscriber", a, payload)) continue;
    ++n;
    announce_publishers(me, api, s.topic, payload);
  }
  const std::string service_api =
      "rosrpc://" + ros::network::getHost() + ":" + std::to_string(ros::ConnectionManager::instance()->getTCPPort());
  for (const std::string& service : services_) {
    XmlRpc::XmlRpcValue a = args({me, service, service_api, api});
    n += call("registerService", a, payload) ? 1 : 0;
  }
  return n;
}

}  // namespace eqd
