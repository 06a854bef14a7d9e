<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS 0.10 configuration for a learner and its actors on one host
     (loopback only). See docs/ARCHITECTURE.md "DDS configuration" for why each
     limit has the value it has. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo"/>
      </Interfaces>
      <!-- lo has no multicast: discovery by unicast to the peers below. -->
      <AllowMulticast>false</AllowMulticast>
      <!-- lo's MTU is 64 KiB: few large datagrams instead of 1344-byte fragments. -->
      <MaxMessageSize>65000B</MaxMessageSize>
      <FragmentSize>62000B</FragmentSize>
    </General>
    <Discovery>
      <!-- A peer killed with SIGKILL is dropped after this long (default 10 s): its
           reliable readers stop holding back the writers sooner. -->
      <LeaseDuration>3s</LeaseDuration>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>60</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
    </Discovery>
    <Internal>
      <!-- No sample larger than this is assembled (DDS drops it, with a warning):
           twice the largest a run sends (a record of service.max_record_bytes,
           64 MiB; weights are 28 MB at paper size), so a stranger's 1 GB sample
           costs no reader that memory. -->
      <MaxSampleSize>128MiB</MaxSampleSize>
      <!-- A weights sample (28 MB at paper size) arrives as a burst; ask for the
           largest buffer the kernel allows (net.core.rmem_max). -->
      <SocketReceiveBufferSize min="default" max="64MiB"/>
      <!-- Must hold the largest sample that may need retransmitting. -->
      <MaxQueuedRexmitBytes>64MiB</MaxQueuedRexmitBytes>
      <Watermarks>
        <WhcHigh>64MiB</WhcHigh>
        <!-- Fixed at WhcHigh: the adaptive watermark reacts to retransmits, which lo
             does not have, and left ddsperf at 821 KB samples bimodal from one run to
             the next (1 or 3-4 k samples/s; fixed: 2.6-3.3 k every run). -->
        <WhcAdaptive>false</WhcAdaptive>
      </Watermarks>
    </Internal>
  </Domain>
</CycloneDDS>
