<!--
  Navigate with replanning and recovery, in the style of Nav2's
  navigate_to_pose_w_replanning_and_recovery.xml, built from BehaviorTree.CPP's own control
  nodes so that BehaviorTree.CPP and btc both run it: SubTrees with remapped ports
  (goal="{goal}" path="{path}"), _autoremap and _description.  Written for btc's tests.
-->
<root BTCPP_format="4" main_tree_to_execute="NavigateWithRecovery">
  <BehaviorTree ID="NavigateWithRecovery">
    <RetryUntilSuccessful num_attempts="6" _description="retry navigation six times">
      <Fallback>
        <ReactiveSequence>
          <SubTree ID="ComputePath" goal="{goal}" path="{path}"/>
          <SubTree ID="Follow" _autoremap="true"/>
        </ReactiveSequence>
        <ForceFailure>
          <ReactiveFallback>
            <GoalUpdated/>
            <SubTree ID="RecoveryActions" _autoremap="true" _description="clear, spin, wait, back up"/>
          </ReactiveFallback>
        </ForceFailure>
      </Fallback>
    </RetryUntilSuccessful>
  </BehaviorTree>
  <BehaviorTree ID="ComputePath">
    <Fallback>
      <ComputePathToPose goal="{goal}" path="{path}" planner_id="GridBased"/>
      <ClearEntireCostmap service_name="global_costmap/clear_entirely_global_costmap"/>
    </Fallback>
  </BehaviorTree>
  <BehaviorTree ID="Follow">
    <Fallback>
      <FollowPath path="{path}" controller_id="{controller}"/>
      <ClearEntireCostmap service_name="local_costmap/clear_entirely_local_costmap"/>
    </Fallback>
  </BehaviorTree>
  <BehaviorTree ID="RecoveryActions">
    <Sequence>
      <ClearEntireCostmap service_name="local_costmap/clear_entirely_local_costmap"/>
      <Spin spin_dist="1.57"/>
      <Wait wait_duration="5"/>
      <BackUp backup_dist="0.3" backup_speed="0.05"/>
    </Sequence>
  </BehaviorTree>
  <TreeNodesModel>
    <Action ID="ComputePathToPose">
      <input_port name="goal" type="std::string"/>
      <output_port name="path" type="std::string"/>
      <input_port name="planner_id" type="std::string"/>
    </Action>
    <Action ID="FollowPath">
      <input_port name="path" type="std::string"/>
      <input_port name="controller_id" type="std::string"/>
    </Action>
    <Action ID="ClearEntireCostmap">
      <input_port name="service_name" type="std::string"/>
    </Action>
    <Action ID="Spin">
      <input_port name="spin_dist" type="double"/>
    </Action>
    <Action ID="Wait">
      <input_port name="wait_duration" type="int"/>
    </Action>
    <Action ID="BackUp">
      <input_port name="backup_dist" type="double"/>
      <input_port name="backup_speed" type="double"/>
    </Action>
    <Condition ID="GoalUpdated"/>
    <SubTree ID="ComputePath">
      <input_port name="goal" type="std::string"/>
      <output_port name="path" type="std::string"/>
    </SubTree>
  </TreeNodesModel>
</root>
