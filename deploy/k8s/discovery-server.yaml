# The Fast DDS Discovery Server of the fleet (`fastdds discovery`, fastdds-tools): clients and
# curbd replicas name it in ROS_DISCOVERY_SERVER ("curb-discovery:11811", server id 0). For
# redundancy run a second one (server id 1) and list both, "curb-discovery:11811;curb-discovery-1:11811":
# either keeps discovery working for new participants (tests/integration/fleet_netns_test.sh).
apiVersion: apps/v1
kind: Deployment
metadata:
  name: curb-discovery
  labels: {app: curb-discovery}
spec:
  replicas: 1
  selector:
    matchLabels: {app: curb-discovery}
  template:
    metadata:
      labels: {app: curb-discovery}
    spec:
      securityContext:
        runAsNonRoot: true
      containers:
        - name: discovery
          image: curb:latest
          command: ["fastdds", "discovery", "-i", "0", "-l", "0.0.0.0", "-p", "11811"]
          ports:
            - {containerPort: 11811, protocol: UDP}
          resources:
            requests: {cpu: 100m, memory: 64Mi}
            limits: {cpu: 500m, memory: 128Mi}
---
apiVersion: v1
kind: Service
metadata:
  name: curb-discovery
spec:
  selector: {app: curb-discovery}
  ports:
    - {name: discovery, port: 11811, targetPort: 11811, protocol: UDP}
