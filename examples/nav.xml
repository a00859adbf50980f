<!--
  A navigation tree in the style of Nav2's behavior_trees: replan at 1 Hz, follow the path,
  and run recovery behaviours when either fails (docs/formats.md converts it).
-->
<root BTCPP_format="4" main_tree_to_execute="GoToGoal">
  <BehaviorTree ID="GoToGoal">
    <RecoveryNode number_of_retries="4" name="GoToGoalWithRecovery">
      <PipelineSequence name="PlanAndFollow">
        <RateController hz="1.0">
          <RecoveryNode number_of_retries="1" name="PlanWithRecovery">
            <ComputePathToPose goal="{goal}" path="{path}" planner_id="GridBased"/>
            <ClearEntireCostmap name="ClearGlobalCostmap" service_name="global_costmap/clear_entirely_global_costmap"/>
          </RecoveryNode>
        </RateController>
        <FollowPath path="{path}" controller_id="FollowPath"/>
      </PipelineSequence>
      <SubTree ID="Recoveries"/>
    </RecoveryNode>
  </BehaviorTree>
  <BehaviorTree ID="Recoveries">
    <ReactiveFallback name="RecoveryFallback">
      <GoalUpdated/>
      <RoundRobin name="RecoveryActions">
        <Sequence>
          <ClearEntireCostmap service_name="local_costmap/clear_entirely_local_costmap"/>
          <Spin spin_dist="1.57"/>
        </Sequence>
        <Wait wait_duration="5"/>
        <BackUp backup_dist="0.30" backup_speed="0.05"/>
      </RoundRobin>
    </ReactiveFallback>
  </BehaviorTree>
  <TreeNodesModel>
    <Action ID="ComputePathToPose">
      <input_port name="goal" type="geometry_msgs::msg::PoseStamped"/>
      <output_port name="path" type="nav_msgs::msg::Path"/>
      <input_port name="planner_id" type="std::string"/>
    </Action>
    <Action ID="FollowPath">
      <input_port name="path" type="nav_msgs::msg::Path"/>
      <input_port name="controller_id" type="std::string"/>
    </Action>
    <Condition ID="GoalUpdated"/>
    <Control ID="RecoveryNode">
      <input_port name="number_of_retries" type="int"/>
    </Control>
  </TreeNodesModel>
</root>
