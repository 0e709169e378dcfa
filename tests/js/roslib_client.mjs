// A second, independent rosbridge client for the tests: roslib (RobotWebTools' JavaScript library).
// Usage: node roslib_client.mjs ws://127.0.0.1:PORT
// Connects, asks rosapi for the type of /cmd_vel, subscribes to /scan, and once two scans have
// arrived drives forward at 0.1 m/s, 10 times a second for 1 s. Prints one JSON line with what it saw.
import { Ros, Topic } from 'roslib';

const url = process.argv[2];
const ros = new Ros({ url });
const fail = (why) => { console.error(why); process.exit(2); };
setTimeout(() => fail('timed out'), 10000).unref();
ros.on('error', (error) => fail(`connection error: ${error}`));

ros.on('connection', () => {
  ros.getTopicType('/cmd_vel', (cmdType) => {
    const stamped = cmdType.endsWith('TwistStamped');
    const twist = { linear: { x: 0.1, y: 0, z: 0 }, angular: { x: 0, y: 0, z: 0 } };
    const command = stamped ? { header: { frame_id: '' }, twist } : twist;
    const cmdVel = new Topic({ ros, name: '/cmd_vel', messageType: cmdType });
    const scan = new Topic({ ros, name: '/scan', messageType: 'sensor_msgs/LaserScan' });
    const seen = { cmdType, scans: 0, beams: [], angleIncrement: null, published: 0 };
    scan.subscribe((message) => {
      seen.scans += 1;
      seen.beams.push(message.ranges.length);
      seen.angleIncrement = message.angle_increment;
      if (seen.scans === 2) {
        const timer = setInterval(() => {
          cmdVel.publish(command);
          seen.published += 1;
          if (seen.published === 10) {
            clearInterval(timer);
            scan.unsubscribe();
            console.log(JSON.stringify(seen));
            setTimeout(() => { ros.close(); process.exit(0); }, 100);
          }
        }, 100);
      }
    });
  }, (error) => fail(`getTopicType failed: ${error}`));
});
