<?xml version="1.0" encoding="UTF-8" ?>
<!--
  iwm QoS classes, loaded by every service whatever participant profile it uses
  (docs/architecture.md has the topic/QoS table). Keyed topics keep the latest sample per key.
  PREALLOCATED_WITH_REALLOC: our types hold unbounded sequences (clouds, traces).
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <data_writer profile_name="iwm_sensor_writer">
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <publishMode><kind>ASYNCHRONOUS</kind></publishMode>
      </qos>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>2</depth></historyQos>
      </topic>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="iwm_sensor_reader">
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>2</depth></historyQos>
      </topic>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- Camera clouds and images (5-15 MB a second at 30 Hz). Their types are bounded
         (idl/camera.idl), so between the processes of one host Fast DDS delivers them by
         data-sharing: the writer serialises a frame once into a shared-memory pool and the
         reader deserialises it from there, instead of copying it through the shared-memory
         transport in 64 KB fragments. The pool holds max_samples + extra_samples frames of the
         type's maximum size (mapped, touched only as used); a pool slot is reused once every
         reader has taken it, and a write waits at most max_blocking_time for one, so a stuck
         local reader costs the camera a frame, never its loop. Participants under DDS Security
         get the frames through the shared-memory transport (the services switch data-sharing
         off there: it would bypass the encrypted RTPS messages).
         Synchronous: the camera's own thread copies the frame into the pool and notifies the
         readers; with the asynchronous mode's extra thread hop the cloud's arrival p99 was
         1.4-1.9 times as long (5.9-6.2 against 3.1-4.3 ms, docs/perception-results.md section 5).
         Not for other hosts: a cloud is ~75 UDP fragments sent in one burst, more than a
         socket's receive buffer, and best effort drops the whole sample for one lost fragment.
         Over UDP-only loopback not one 640x480 cloud arrived, even at 1 Hz (asynchronous
         mode too). Remote tools subscribe to the soil data, not to the raw frames. -->
    <data_writer profile_name="iwm_stream_writer">
      <qos>
        <reliability>
          <kind>BEST_EFFORT</kind>
          <max_blocking_time><sec>0</sec><nanosec>20000000</nanosec></max_blocking_time>
        </reliability>
        <durability><kind>VOLATILE</kind></durability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
        <data_sharing><kind>AUTOMATIC</kind></data_sharing>
      </qos>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>2</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>2</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>2</max_samples_per_instance>
          <allocated_samples>2</allocated_samples>
          <extra_samples>4</extra_samples>
        </resourceLimitsQos>
      </topic>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="iwm_stream_reader">
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>AUTOMATIC</kind></data_sharing>
      </qos>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>2</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>2</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>2</max_samples_per_instance>
          <allocated_samples>2</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <data_writer profile_name="iwm_state_writer">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>5000</max_samples>
          <max_instances>5000</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <!-- Heartbeat every 250 ms (Fast DDS default 3 s): a sample lost on a lossy Wi-Fi link is
           repaired within a fraction of a second; only sent while something is unacknowledged. -->
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>250000000</nanosec></heartbeatPeriod>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="iwm_state_reader">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>5000</max_samples>
          <max_instances>5000</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- Commands and events: reliable, transient local so a late-joining executor still sees a
         command; keyed by their id, so a receiver can tell a repeat from a new one. -->
    <data_writer profile_name="iwm_command_writer">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>5000</max_samples>
          <max_instances>5000</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <!-- Heartbeat every 250 ms (Fast DDS default 3 s): a sample lost on a lossy Wi-Fi link is
           repaired within a fraction of a second; only sent while something is unacknowledged. -->
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>250000000</nanosec></heartbeatPeriod>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="iwm_command_reader">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>5000</max_samples>
          <max_instances>5000</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <data_writer profile_name="iwm_event_writer">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>5000</max_samples>
          <max_instances>5000</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <!-- Heartbeat every 250 ms (Fast DDS default 3 s): a sample lost on a lossy Wi-Fi link is
           repaired within a fraction of a second; only sent while something is unacknowledged. -->
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>250000000</nanosec></heartbeatPeriod>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="iwm_event_reader">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>5000</max_samples>
          <max_instances>5000</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>
  </profiles>
</dds>
