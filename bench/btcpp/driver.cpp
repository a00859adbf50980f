// A test driver for BehaviorTree.CPP 4: ticks XML trees whose leaves answer from a deterministic
// function, and prints what happened as JSON, one line per job.
//
// btc's differential test (bench/btcpp/harness.py) runs the same trees in btc with the same
// function and compares.  Jobs come on standard input, fields separated by tabs:
//
//   job    PATH.xml             the file to load (BehaviorTreeFactory::createTreeFromFile)
//   ticks  N                    how many times to tick the root (tickExactlyOnce)
//   seed   S                    mixed into the status function
//   leaf   KIND NAME [PORT...]  register NAME (KIND action or condition) with these input ports
//   run                         load, tick, print one JSON line, forget the job
//
// Output, after "@btc ": {"ticks": [{"status": "RUNNING", "events": [["tick", "a0", "SUCCESS"],
// ["halt", "a1"]]}, ...]} or {"error": "..."} when BehaviorTree.CPP refuses the file or throws.
// "halt" events (an action halted while RUNNING) are recorded for the comparison of halts once
// btc has them.
//
// The nodes BtcParallel, BtcRepeat and BtcRetry are reference implementations of btc's own
// parallel(m), repeat(n) and retry(n), which BehaviorTree.CPP has no node for; btc's XML export
// declares them in TreeNodesModel (docs/formats.md).

#include <behaviortree_cpp/action_node.h>
#include <behaviortree_cpp/bt_factory.h>
#include <behaviortree_cpp/condition_node.h>
#include <behaviortree_cpp/control_node.h>
#include <behaviortree_cpp/decorator_node.h>

#include <cstdint>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

namespace
{

// -- the deterministic status function (bench/btcpp/harness.py: leaf_status) --------------------

uint32_t fnv1a(const std::string& text)
{
  uint32_t h = 2166136261u;
  for(unsigned char c : text)
  {
    h ^= c;
    h *= 16777619u;
  }
  return h;
}

uint32_t mix(uint32_t x)
{
  x ^= x >> 16;
  x *= 0x7feb352du;
  x ^= x >> 15;
  x *= 0x846ca68bu;
  x ^= x >> 16;
  return x;
}

BT::NodeStatus leafStatus(const std::string& name, bool condition, uint32_t tick, uint32_t count,
                          uint32_t seed)
{
  const uint32_t x =
      mix(fnv1a(name) ^ mix(tick * 0x9E3779B1u + count * 0x85EBCA77u + seed * 0xC2B2AE3Du));
  if(condition)
  {
    return (x % 2 == 0) ? BT::NodeStatus::SUCCESS : BT::NodeStatus::FAILURE;
  }
  const uint32_t r = x % 8;
  return r < 3 ? BT::NodeStatus::SUCCESS :
                 (r < 6 ? BT::NodeStatus::FAILURE : BT::NodeStatus::RUNNING);
}

// -- the run being recorded ------------------------------------------------------------------------

struct Run
{
  uint32_t tick = 0;  // 1-based number of the root tick under way
  uint32_t seed = 0;
  std::map<std::string, uint32_t> counts;  // leaf name -> ticks so far
  std::vector<std::string> events;         // JSON arrays of the current tick
};

Run run;

std::string jsonString(const std::string& text)
{
  std::ostringstream out;
  out << '"';
  for(unsigned char c : text)
  {
    switch(c)
    {
      case '"':
        out << "\\\"";
        break;
      case '\\':
        out << "\\\\";
        break;
      case '\n':
        out << "\\n";
        break;
      case '\r':
        out << "\\r";
        break;
      case '\t':
        out << "\\t";
        break;
      default:
        if(c < 0x20)
        {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out << buf;
        }
        else
        {
          out << c;
        }
    }
  }
  out << '"';
  return out.str();
}

const char* statusName(BT::NodeStatus s)
{
  switch(s)
  {
    case BT::NodeStatus::SUCCESS:
      return "SUCCESS";
    case BT::NodeStatus::FAILURE:
      return "FAILURE";
    case BT::NodeStatus::RUNNING:
      return "RUNNING";
    case BT::NodeStatus::SKIPPED:
      return "SKIPPED";
    default:
      return "IDLE";
  }
}

BT::NodeStatus answer(const std::string& id, bool condition)
{
  const uint32_t count = run.counts[id]++;
  const BT::NodeStatus s = leafStatus(id, condition, run.tick, count, run.seed);
  run.events.push_back("[\"tick\", " + jsonString(id) + ", \"" + statusName(s) + "\"]");
  return s;
}

// -- generic leaves --------------------------------------------------------------------------------

class Action : public BT::ActionNodeBase
{
public:
  Action(const std::string& name, const BT::NodeConfig& config, std::string id)
    : BT::ActionNodeBase(name, config), id_(std::move(id))
  {}
  BT::NodeStatus tick() override
  {
    return answer(id_, false);
  }
  void halt() override
  {
    run.events.push_back("[\"halt\", " + jsonString(id_) + "]");
  }

private:
  std::string id_;
};

class Condition : public BT::ConditionNode
{
public:
  Condition(const std::string& name, const BT::NodeConfig& config, std::string id)
    : BT::ConditionNode(name, config), id_(std::move(id))
  {}
  BT::NodeStatus tick() override
  {
    return answer(id_, true);
  }

private:
  std::string id_;
};

// -- btc's own nodes (docs/semantics.md), for the XML btc exports where BT.CPP has none -------------

// btc's parallel(m): every child is ticked on every tick; SUCCESS once m succeed, FAILURE once
// more than N - m fail.  While it is RUNNING its children keep running; when it completes it
// halts the children still RUNNING, left to right (docs/semantics.md, "Who halts whom").
class BtcParallel : public BT::ControlNode
{
public:
  BtcParallel(const std::string& name, const BT::NodeConfig& config)
    : BT::ControlNode(name, config)
  {}
  static BT::PortsList providedPorts()
  {
    return { BT::InputPort<int>("success_count") };
  }
  BT::NodeStatus tick() override
  {
    int m = 0;
    if(!getInput("success_count", m))
    {
      throw BT::RuntimeError("BtcParallel needs success_count");
    }
    setStatus(BT::NodeStatus::RUNNING);
    const int n = int(childrenCount());
    int ok = 0;
    int ko = 0;
    for(int i = 0; i < n; i++)
    {
      const BT::NodeStatus s = children_nodes_[i]->executeTick();
      ok += s == BT::NodeStatus::SUCCESS;
      ko += s == BT::NodeStatus::FAILURE;
    }
    for(int i = 0; i < n; i++)
    {
      if(children_nodes_[i]->status() != BT::NodeStatus::RUNNING)
      {
        haltChild(i);  // only resets the status of a child that completed
      }
    }
    if(ok < m && ko <= n - m)
    {
      return BT::NodeStatus::RUNNING;
    }
    resetChildren();  // halts the children still RUNNING, left to right
    return ok >= m ? BT::NodeStatus::SUCCESS : BT::NodeStatus::FAILURE;
  }
  void halt() override
  {
    BT::ControlNode::halt();
  }
};

// btc's repeat(n) (win = SUCCESS) and retry(n) (win = FAILURE): one child tick per tick; each win
// is counted, the n-th returns it and the ones before RUNNING; the other outcome resets the count.
class BtcCounter : public BT::DecoratorNode
{
public:
  BtcCounter(const std::string& name, const BT::NodeConfig& config, BT::NodeStatus win,
             const char* port)
    : BT::DecoratorNode(name, config), win_(win), port_(port)
  {}
  BT::NodeStatus tick() override
  {
    int n = 0;
    if(!getInput(port_, n))
    {
      throw BT::RuntimeError("missing port ", port_);
    }
    setStatus(BT::NodeStatus::RUNNING);
    const BT::NodeStatus s = child_node_->executeTick();
    if(s == BT::NodeStatus::RUNNING)
    {
      return s;
    }
    resetChild();
    if(s == win_)
    {
      if(++count_ >= n)
      {
        count_ = 0;
        return win_;
      }
      return BT::NodeStatus::RUNNING;
    }
    count_ = 0;
    return s;
  }
  void halt() override
  {
    count_ = 0;
    BT::DecoratorNode::halt();
  }

private:
  BT::NodeStatus win_;
  const char* port_;
  int count_ = 0;
};

void registerBtcNodes(BT::BehaviorTreeFactory& factory)
{
  factory.registerNodeType<BtcParallel>("BtcParallel");
  for(const auto& [id, win, port] :
      { std::make_tuple("BtcRepeat", BT::NodeStatus::SUCCESS, "num_cycles"),
        std::make_tuple("BtcRetry", BT::NodeStatus::FAILURE, "num_attempts") })
  {
    BT::TreeNodeManifest manifest;
    manifest.type = BT::NodeType::DECORATOR;
    manifest.registration_ID = id;
    manifest.ports = { BT::InputPort<int>(port) };
    const BT::NodeStatus w = win;
    const char* p = port;
    factory.registerBuilder(manifest, [w, p](const std::string& name,
                                             const BT::NodeConfig& config) {
      return std::make_unique<BtcCounter>(name, config, w, p);
    });
  }
}

struct Job
{
  std::string path;
  uint32_t ticks = 20;
  uint32_t seed = 0;
  std::vector<std::vector<std::string>> leaves;  // kind, name, ports...
};

std::string runJob(const Job& job)
{
  run = Run();
  run.seed = job.seed;
  BT::BehaviorTreeFactory factory;
  registerBtcNodes(factory);
  for(const auto& leaf : job.leaves)
  {
    const std::string& kind = leaf[0];
    const std::string id = leaf[1];
    if(factory.builtinNodes().count(id) || factory.manifests().count(id))
    {
      continue;  // BehaviorTree.CPP's own node types keep their meaning
    }
    BT::TreeNodeManifest manifest;
    manifest.type = kind == "condition" ? BT::NodeType::CONDITION : BT::NodeType::ACTION;
    manifest.registration_ID = id;
    for(size_t i = 2; i < leaf.size(); i++)
    {
      manifest.ports.insert(BT::InputPort(leaf[i]));
    }
    const bool condition = kind == "condition";
    factory.registerBuilder(manifest, [id, condition](const std::string& name,
                                                      const BT::NodeConfig& config)
                                          -> std::unique_ptr<BT::TreeNode> {
      if(condition)
      {
        return std::make_unique<Condition>(name, config, id);
      }
      return std::make_unique<Action>(name, config, id);
    });
  }
  std::ostringstream out;
  try
  {
    BT::Tree tree = factory.createTreeFromFile(job.path);
    out << "{\"ticks\": [";
    for(uint32_t t = 1; t <= job.ticks; t++)
    {
      run.tick = t;
      run.events.clear();
      const BT::NodeStatus s = tree.tickExactlyOnce();
      out << (t > 1 ? ", " : "") << "{\"status\": \"" << statusName(s) << "\", \"events\": [";
      for(size_t i = 0; i < run.events.size(); i++)
      {
        out << (i ? ", " : "") << run.events[i];
      }
      out << "]}";
    }
    out << "]}";
  }
  catch(const std::exception& e)
  {
    return "{\"error\": " + jsonString(e.what()) + "}";
  }
  return out.str();
}

std::vector<std::string> split(const std::string& line)
{
  std::vector<std::string> fields;
  std::string field;
  std::istringstream in(line);
  while(std::getline(in, field, '\t'))
  {
    fields.push_back(field);
  }
  return fields;
}

}  // namespace

int main()
{
  Job job;
  std::string line;
  while(std::getline(std::cin, line))
  {
    const auto f = split(line);
    if(f.empty())
    {
      continue;
    }
    if(f[0] == "job" && f.size() == 2)
    {
      job = Job();
      job.path = f[1];
    }
    else if(f[0] == "ticks" && f.size() == 2)
    {
      job.ticks = uint32_t(std::stoul(f[1]));
    }
    else if(f[0] == "seed" && f.size() == 2)
    {
      job.seed = uint32_t(std::stoul(f[1]));
    }
    else if(f[0] == "leaf" && f.size() >= 3)
    {
      job.leaves.emplace_back(f.begin() + 1, f.end());
    }
    else if(f[0] == "run")
    {
      // a prefix: nodes of the files under test may print to stdout themselves
      const std::string result = runJob(job);
      std::cout << "\n@btc " << result << std::endl;
    }
    else
    {
      std::cerr << "driver: bad line: " << line << std::endl;
      return 2;
    }
  }
  return 0;
}
