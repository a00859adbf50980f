<?xml version="1.0"?>
<!-- A BehaviorTree.CPP 3 style file written for btc's tests: no BTCPP_format, explicit node
     forms, SequenceStar, the old RetryUntilSuccesful spelling, SubTreePlus, Parallel threshold. -->
<root main_tree_to_execute="Patrol">
  <BehaviorTree ID="Patrol">
    <SequenceStar name="patrol_loop">
      <Condition ID="BatteryOK" min_level="20"/>
      <RetryUntilSuccesful num_attempts="3">
        <Action ID="MoveBase" goal="1;2;3"/>
      </RetryUntilSuccesful>
      <Parallel threshold="2">
        <Action ID="Scan" sweep="0.5"/>
        <Action ID="Listen"/>
        <Inverter>
          <Condition ID="Alarm"/>
        </Inverter>
      </Parallel>
      <SubTreePlus ID="Report" __autoremap="true"/>
    </SequenceStar>
  </BehaviorTree>
  <BehaviorTree ID="Report">
    <Fallback>
      <Action ID="SendReport" channel="radio" retries="2"/>
      <ForceSuccess>
        <Action ID="LogLocally"/>
      </ForceSuccess>
    </Fallback>
  </BehaviorTree>
</root>
