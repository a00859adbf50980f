<?xml version="1.0" encoding="UTF-8"?>
<root BTCPP_format="4">
  <BehaviorTree ID="CloseDoor">
    <Sequence>
      <Fallback>
        <IsDoorClosed/>
        <RetryUntilSuccessful num_attempts="4">
          <PushDoor force="12"/>
        </RetryUntilSuccessful>
      </Fallback>
      <ForceFailure>
        <AlwaysSuccess/>
      </ForceFailure>
    </Sequence>
  </BehaviorTree>
</root>
