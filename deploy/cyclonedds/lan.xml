<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS 0.10 configuration for a learner and its actors on several hosts
     of one LAN. Cyclone expands ${VAR} in every value, so one file serves every
     host; deploy/launch.sh, deploy/slurm/ and tests/netns/ set the variables:

       LAW_DDS_ADDRESS    this host's IPv4 address on the LAN; the interface that
                          carries it is the one DDS uses (required)
       LAW_DDS_PEERS      comma-separated addresses (or host names) to send
                          discovery to by unicast: the learner's address on an
                          actor host; empty with multicast discovery
       LAW_DDS_MULTICAST  false (default): unicast discovery to LAW_DDS_PEERS;
                          true: discovery and data by multicast (239.255.0.1)
       LAW_DDS_LEASE      participant lease (default 3s, as loopback.xml)

     See docs/ARCHITECTURE.md "The service" for why each limit has its value. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces>
        <NetworkInterface address="${LAW_DDS_ADDRESS:?set LAW_DDS_ADDRESS to this host's address on the LAN (deploy/cyclonedds/lan.xml)}"/>
      </Interfaces>
      <AllowMulticast>${LAW_DDS_MULTICAST:-false}</AllowMulticast>
      <!-- Ethernet's MTU: Cyclone's defaults (14720 B messages of 1344 B fragments). -->
    </General>
    <Discovery>
      <!-- A peer not heard from for this long is gone: its readers stop holding
           back writers, and the learner counts the actor as not live. A host
           cut off for longer is rediscovered when the link returns (SPDP goes
           out every 0.8 lease). -->
      <LeaseDuration>${LAW_DDS_LEASE:-3s}</LeaseDuration>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>60</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="${LAW_DDS_PEERS:-}"/>
      </Peers>
    </Discovery>
    <Internal>
      <!-- No sample larger than this is assembled (DDS drops it, with a warning):
           twice the largest a run sends (a record of service.max_record_bytes,
           64 MiB; weights are 28 MB at paper size), so a stranger's 1 GB sample
           costs no reader that memory. -->
      <MaxSampleSize>128MiB</MaxSampleSize>
      <SocketReceiveBufferSize min="default" max="64MiB"/>
      <MaxQueuedRexmitBytes>64MiB</MaxQueuedRexmitBytes>
      <Watermarks>
        <WhcHigh>64MiB</WhcHigh>
      </Watermarks>
    </Internal>
  </Domain>
</CycloneDDS>
