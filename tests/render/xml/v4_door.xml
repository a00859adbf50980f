<?xml version="1.0" encoding="UTF-8"?>
<!-- BehaviorTree.CPP 4 style, written for btc's tests: compact node forms, an include, typed
     ports in TreeNodesModel, a Repeat with a blackboard count and an unknown decorator. -->
<root BTCPP_format="4" main_tree_to_execute="MainTree">
  <include path="subtrees/door_subtrees.xml"/>
  <BehaviorTree ID="MainTree">
    <ReactiveSequence>
      <IsDoorOpen side="front"/>
      <Repeat num_cycles="{passes}">
        <PassThroughDoor speed="0.8" careful="true" label="007"/>
      </Repeat>
      <Timeout msec="1500">
        <SubTree ID="CloseDoor"/>
      </Timeout>
    </ReactiveSequence>
  </BehaviorTree>
  <TreeNodesModel>
    <Condition ID="IsDoorOpen">
      <input_port name="side" type="std::string"/>
    </Condition>
    <Action ID="PassThroughDoor">
      <input_port name="speed" type="double" default="1.0"/>
      <input_port name="careful" type="bool"/>
      <input_port name="label" type="std::string"/>
      <output_port name="passed" type="int"/>
    </Action>
  </TreeNodesModel>
</root>
