<?xml version="1.0" encoding="UTF-8" ?>
<!-- QoS of the ans service. Loaded by ans::dds::load_qos_profiles() before any default QoS is read.
     Transports, discovery servers and security are set in code from DdsConfig (dds/participant.cpp).
     Topic -> profile map: docs/DDS.md. Liveliness: 1 s lease so a dead worker is noticed within 2 s. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <!-- No intra-process shortcut: participants of one process talk as those of two do (UDP / data-sharing). The
       ans processes never talk to themselves (a learning worker's two participants share no topic); only tests
       and tools that host a server beside its workers did, and there Fast DDS 2.9's intra-process delivery
       deadlocked (two services creating writers while a worker deleted a reader: StatefulWriter::
       deliver_sample_to_intraprocesses vs PDP::addWriterProxyData, issue 15). -->
  <library_settings>
    <intraprocess_delivery>OFF</intraprocess_delivery>
  </library_settings>
  <profiles>
    <participant profile_name="ans_participant">
      <rtps>
        <builtin>
          <discovery_config>
            <!-- A silent participant is dropped after 1.5 s (announcements every 250 ms). Not only a backstop:
                 Fast DDS 2.9 misses writer liveliness loss when several remote participants write to one reader
                 (eProsima/Fast-DDS#4373), so with two or more workers this lease is what releases a killed one. -->
            <leaseDuration><sec>1</sec><nanosec>500000000</nanosec></leaseDuration>
            <leaseAnnouncement><nanosec>250000000</nanosec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>

    <!-- Step requests and observation batches (the per-step traffic) have no liveliness lease (infinite, the
         default): with a finite one, Fast DDS 2.9 restarts the reader's liveliness timer for every DATA / DATA_FRAG
         it receives, waking its event thread each time: measured 32-39 context switches per step request in a
         4-env worker, 11-14 without (docs/DDS.md, "Where the CPU goes"). A dead worker is still noticed through
         its control writer's 1 s lease and the 1.5 s participant lease (worker_kill tests).
         Worker -> server: batches of actions. Unkeyed; the server's reader holds one pending request per worker. -->
    <data_writer profile_name="ans_request_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>8</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>8</max_samples><max_instances>1</max_instances>
          <max_samples_per_instance>8</max_samples_per_instance><allocated_samples>8</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <!-- Infinite lease: see the note above. -->
        <liveliness><kind>AUTOMATIC</kind></liveliness>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
    </data_writer>
    <data_reader profile_name="ans_request_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>128</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>128</max_samples><max_instances>1</max_instances>
          <max_samples_per_instance>128</max_samples_per_instance><allocated_samples>128</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <liveliness><kind>AUTOMATIC</kind></liveliness>
        <data_sharing><kind>AUTOMATIC</kind></data_sharing>
      </qos>
    </data_reader>

    <!-- Server -> one worker (its own topic ans_observation_<worker>): observation batches, unkeyed. A worker
         has at most one batch in flight (it waits for it before the next request), so one sample bounds the
         history and the data-sharing pool (2 x ~1.3 MB per worker with the pool's spare). -->
    <data_writer profile_name="ans_observation_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>1</max_samples><max_instances>1</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance><allocated_samples>1</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <!-- Never waits in write() (the service thread): KEEP_LAST replaces the unread batch, and the data-sharing
             pool is reused in order without waiting for readers. -->
        <reliability><kind>RELIABLE</kind><max_blocking_time><sec>0</sec><nanosec>0</nanosec></max_blocking_time></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <!-- Infinite lease: see the note above. -->
        <liveliness><kind>AUTOMATIC</kind></liveliness>
        <data_sharing><kind>AUTOMATIC</kind></data_sharing>
      </qos>
      <!-- 100 ms, not the default 3 s: a join waits for the worker's reader to acknowledge the writer's priming
           sample (DdsService, issue 15), and a reader that dropped the first heartbeat learns at the next one.
           Heartbeats go only while a sample is unacknowledged. -->
      <times><heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod></times>
    </data_writer>
    <data_reader profile_name="ans_observation_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>1</max_samples><max_instances>1</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance><allocated_samples>1</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <liveliness><kind>AUTOMATIC</kind></liveliness>
        <data_sharing><kind>AUTOMATIC</kind></data_sharing>
      </qos>
    </data_reader>

    <!-- Control (join / assign / reset / release / goodbye) and error replies: small, every message matters. -->
    <data_writer profile_name="ans_control_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>256</max_samples><max_instances>64</max_instances>
          <max_samples_per_instance>64</max_samples_per_instance><allocated_samples>16</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>1</sec></lease_duration>
          <announcement_period><nanosec>200000000</nanosec></announcement_period>
        </liveliness>
      </qos>
      <!-- Repairs within 100 ms, not Fast DDS's default 3 s heartbeat period: a sample the reader dropped (written
           before that reader knew this writer: matching is not symmetric in time) comes again at the next
           heartbeat. Seen as ASSIGN arriving 3 s late at a Cyclone DDS client (issue 15). -->
      <times><heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod></times>
    </data_writer>
    <data_reader profile_name="ans_control_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>256</max_samples><max_instances>64</max_instances>
          <max_samples_per_instance>64</max_samples_per_instance><allocated_samples>16</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>1</sec></lease_duration>
        </liveliness>
      </qos>
    </data_reader>

    <!-- Error replies, keyed on the worker they answer: a few per worker, bounded over all workers. -->
    <data_writer profile_name="ans_error_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>4</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>256</max_samples><max_instances>64</max_instances>
          <max_samples_per_instance>4</max_samples_per_instance><allocated_samples>8</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos><reliability><kind>RELIABLE</kind></reliability></qos>
      <!-- Repairs within 100 ms, not Fast DDS's default 3 s heartbeat period: a sample the reader dropped (written
           before that reader knew this writer: matching is not symmetric in time) comes again at the next
           heartbeat. Seen as ASSIGN arriving 3 s late at a Cyclone DDS client (issue 15). -->
      <times><heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod></times>
    </data_writer>
    <data_reader profile_name="ans_error_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>4</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>256</max_samples><max_instances>64</max_instances>
          <max_samples_per_instance>4</max_samples_per_instance><allocated_samples>8</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos><reliability><kind>RELIABLE</kind></reliability></qos>
    </data_reader>

    <!-- Server status: late joiners get the latest one. -->
    <data_writer profile_name="ans_status_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>1</max_samples><max_instances>1</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance><allocated_samples>1</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_writer>
    <!-- Keyed by server name (idl/control.idl): the latest status of each of up to 64 servers of a domain. -->
    <data_reader profile_name="ans_status_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>64</max_samples><max_instances>64</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance><allocated_samples>4</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_reader>

    <!-- Metrics: periodic, a lost sample is replaced by the next. -->
    <data_writer profile_name="ans_metrics_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>16</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>16</max_samples><max_instances>1</max_instances>
          <max_samples_per_instance>16</max_samples_per_instance><allocated_samples>4</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos><reliability><kind>BEST_EFFORT</kind></reliability></qos>
    </data_writer>
    <data_reader profile_name="ans_metrics_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>64</max_samples><max_instances>1</max_instances>
          <max_samples_per_instance>64</max_samples_per_instance><allocated_samples>4</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos><reliability><kind>BEST_EFFORT</kind></reliability></qos>
    </data_reader>

    <!-- Trainer -> workers: chunked weights. Late joiners get the latest version; no data-sharing (256 KiB chunks
         would make a large shared pool). Depth 1024 chunks (256 MiB): one broadcast of the three paper networks is
         ~560 chunks (slam ~75 MB, local ~52 MB, global ~15 MB), all of which a late joiner must find in the history. -->
    <data_writer profile_name="ans_weights_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1024</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>1024</max_samples><max_instances>1</max_instances>
          <max_samples_per_instance>1024</max_samples_per_instance><allocated_samples>4</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
    </data_writer>
    <data_reader profile_name="ans_weights_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1024</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>1024</max_samples><max_instances>1</max_instances>
          <max_samples_per_instance>1024</max_samples_per_instance><allocated_samples>4</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
    </data_reader>

    <!-- Workers -> trainer: step samples, global samples, episode summaries (idl/rollout.idl). RELIABLE, but a
         bounded KEEP_ALL history with max_blocking_time 0: when 32 messages wait for the trainer's acknowledgement,
         write() fails at once and the worker counts a drop, so a slow or stopped trainer never blocks a worker. -->
    <data_writer profile_name="ans_rollout_writer">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos>
          <max_samples>32</max_samples><max_instances>1</max_instances>
          <max_samples_per_instance>32</max_samples_per_instance><allocated_samples>4</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind><max_blocking_time><sec>0</sec><nanosec>0</nanosec></max_blocking_time></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
    </data_writer>
    <data_reader profile_name="ans_rollout_reader">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos>
          <max_samples>256</max_samples><max_instances>1</max_instances>
          <max_samples_per_instance>256</max_samples_per_instance><allocated_samples>8</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
    </data_reader>
  </profiles>
</dds>
