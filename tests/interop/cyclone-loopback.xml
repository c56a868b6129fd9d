<?xml version="1.0" encoding="UTF-8" ?>
<!-- Cyclone DDS on loopback only, to meet the iwm graph's Fast DDS loopback profile
     (config/dds/loopback.xml): no multicast, unicast discovery to 127.0.0.1, where Fast DDS
     participants listen on the well-known ports of participant ids 0-39. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface address="127.0.0.1"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>60</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
